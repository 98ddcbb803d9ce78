include(GoogleTest)
# One test executable per layer, so a layer's tests build against that layer only.
function(granary_test_suite name dir)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  if(sources)
    add_executable(${name} ${sources})
    target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
    target_compile_definitions(${name} PRIVATE GRANARY_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                               GRANARY_BINARY_DIR="${CMAKE_BINARY_DIR}")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 1200)
  endif()
endfunction()
granary_test_suite(test_dem dem granary_dem)
granary_test_suite(test_analysis analysis granary_analysis)
granary_test_suite(test_silo silo granary_silo)
granary_test_suite(test_diagnosis diagnosis granary_diagnosis)
granary_test_suite(test_server server granary_server)
granary_test_suite(test_bench bench granary_silo granary_command_line)
target_include_directories(test_bench PRIVATE ${CMAKE_SOURCE_DIR}/bench)
add_dependencies(test_bench bench_settled_bed)  # its options are tested by running it

# cmake --install into a scratch prefix, then the installed programs run from there.
add_test(NAME Install.PutsProgramsSchemaStudiesAndDocsWhereAPackageWould
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
                 -DPREFIX=${CMAKE_BINARY_DIR}/install-check -P ${CMAKE_CURRENT_SOURCE_DIR}/install_check.cmake)
set_tests_properties(Install.PutsProgramsSchemaStudiesAndDocsWhereAPackageWould PROPERTIES TIMEOUT 120)

# The web page in a real browser (tests/web/web_page_test.py): headless Chromium driven by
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
         COMMAND ${GRANARY_WEB_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/web/web_page_test.py
                 --server $<TARGET_FILE:granary-server> --worker $<TARGET_FILE:granary-worker>
                 --screenshots ${CMAKE_CURRENT_BINARY_DIR}/web-screenshots)
set_tests_properties(WebPage.BrowserSeesProgressResultsPlotsMeasuredDataAndTokenPrompts PROPERTIES TIMEOUT 600)
