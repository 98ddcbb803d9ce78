include(GoogleTest)
# One test executable per layer, so a layer's tests build against that layer only. LABEL: the
# label of the layer's tests whose suite tests/test_labels.cmake does not list.
function(granary_test_suite name dir)
  cmake_parse_arguments(PARSE_ARGV 2 suite "" "LABEL" "")
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  if(sources)
    add_executable(${name} ${sources})
    target_link_libraries(${name} PRIVATE ${suite_UNPARSED_ARGUMENTS} GTest::gtest GTest::gtest_main)
    target_compile_definitions(${name} PRIVATE GRANARY_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                               GRANARY_BINARY_DIR="${CMAKE_BINARY_DIR}")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 1200)
    set_property(GLOBAL APPEND PROPERTY GRANARY_TEST_EXECUTABLES "${name}=${suite_LABEL}")
  endif()
endfunction()
granary_test_suite(test_dem dem granary_dem)
granary_test_suite(test_analysis analysis granary_analysis LABEL unit)
granary_test_suite(test_silo silo granary_silo)
granary_test_suite(test_diagnosis diagnosis granary_diagnosis LABEL unit)
target_include_directories(test_diagnosis PRIVATE ${CMAKE_SOURCE_DIR}/bench)  # diagnosis_power_tally.hpp
granary_test_suite(test_server server granary_server LABEL service)
granary_test_suite(test_bench bench granary_silo granary_command_line LABEL unit)
target_include_directories(test_bench PRIVATE ${CMAKE_SOURCE_DIR}/bench)
add_dependencies(test_bench bench_settled_bed)  # its options are tested by running it

# Test-only: the worker binary with a fake runner, so process-level queue tests (racing workers,
# SIGKILL mid-job) run in seconds and without the engine. Never installed.
add_executable(granary-worker-fake server/support/fake_worker_main.cpp)
target_include_directories(granary-worker-fake PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/server)
target_link_libraries(granary-worker-fake PRIVATE granary_server)
set_target_properties(granary-worker-fake PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# cmake --install into a scratch prefix, then the installed programs run from there.
add_test(NAME Install.PutsProgramsSchemaStudiesAndDocsWhereAPackageWould
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
                 -DPREFIX=${CMAKE_BINARY_DIR}/install-check -P ${CMAKE_CURRENT_SOURCE_DIR}/install_check.cmake)
set_tests_properties(Install.PutsProgramsSchemaStudiesAndDocsWhereAPackageWould PROPERTIES TIMEOUT 120)

# The web page in a real browser (tests/web/test_web_page.py): headless Chromium driven by
# chromedriver and selenium against a granary-server and granary-worker of this build. The
# interpreter is the first that has selenium (Debian's python3-selenium is in /usr/bin/python3,
# which another python3 earlier on PATH may lack); without one the test runs anyway and fails
# saying what is missing.
find_program(_granary_path_python NAMES python3 NO_CACHE)
set(GRANARY_WEB_PYTHON "")
foreach(candidate /usr/bin/python3 ${_granary_path_python})
  if(EXISTS ${candidate} AND NOT GRANARY_WEB_PYTHON)
    execute_process(COMMAND ${candidate} -c "import selenium" RESULT_VARIABLE _no_selenium OUTPUT_QUIET ERROR_QUIET)
    if(_no_selenium EQUAL 0)
      set(GRANARY_WEB_PYTHON ${candidate})
    endif()
  endif()
endforeach()
if(NOT GRANARY_WEB_PYTHON)
  set(GRANARY_WEB_PYTHON /usr/bin/python3)
endif()
add_test(NAME WebPage.BrowserSeesProgressResultsPlotsMeasuredDataAndTokenPrompts
         COMMAND ${GRANARY_WEB_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/web/test_web_page.py
                 --server $<TARGET_FILE:granary-server> --worker $<TARGET_FILE:granary-worker>
                 --screenshots ${CMAKE_CURRENT_BINARY_DIR}/web-screenshots)
set_tests_properties(WebPage.BrowserSeesProgressResultsPlotsMeasuredDataAndTokenPrompts PROPERTIES TIMEOUT 600)
# Workers on a real Slurm cluster of one node that the test starts and stops itself
# (tests/slurm/slurm_cluster_test.py): granary slurm submit, scancel of a task mid-run, the job
# finished by another task from the checkpoint it uploaded. Exit 77 (skipped) only where Slurm
# cannot start: not root, or the slurm-wlm and munge packages missing.
add_test(NAME Slurm.CancelledArrayTaskIsFinishedByAnotherFromItsUploadedCheckpoint
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_cluster_test.py
                 --server $<TARGET_FILE:granary-server> --worker $<TARGET_FILE:granary-worker>
                 --client $<TARGET_FILE:granary>)
set_tests_properties(Slurm.CancelledArrayTaskIsFinishedByAnotherFromItsUploadedCheckpoint
                     PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 LABELS service)

set_tests_properties(Install.PutsProgramsSchemaStudiesAndDocsWhereAPackageWould
                     WebPage.BrowserSeesProgressResultsPlotsMeasuredDataAndTokenPrompts PROPERTIES LABELS service)

# Labels (tests/test_labels.cmake): the discovered tests get theirs when ctest reads them, after
# the executables' own lists (so this comes after every granary_test_suite); the tests added here
# must carry one already.
include(test_labels.cmake)
get_property(granary_test_executables GLOBAL PROPERTY GRANARY_TEST_EXECUTABLES)
set(labels_include ${CMAKE_CURRENT_BINARY_DIR}/label_discovered_tests_include.cmake)
file(WRITE ${labels_include}
     "set(GRANARY_TEST_EXECUTABLES [==[${granary_test_executables}]==])\n"
     "set(GRANARY_CMAKE [==[${CMAKE_COMMAND}]==])\n"
     "set(GRANARY_TESTS_SOURCE_DIR [==[${CMAKE_CURRENT_SOURCE_DIR}]==])\n"
     "include([==[${CMAKE_CURRENT_SOURCE_DIR}/label_discovered_tests.cmake]==])\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${labels_include})
get_property(granary_plain_tests DIRECTORY PROPERTY TESTS)
foreach(test IN LISTS granary_plain_tests)
  get_test_property(${test} LABELS labels)
  list(LENGTH labels count)
  if(NOT count EQUAL 1 OR NOT labels IN_LIST GRANARY_TEST_LABELS)
    message(FATAL_ERROR "test ${test} must carry exactly one of the labels ${GRANARY_TEST_LABELS}, not '${labels}'")
  endif()
endforeach()
