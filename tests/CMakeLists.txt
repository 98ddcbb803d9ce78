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
granary_test_suite(test_server server granary_server)
granary_test_suite(test_bench bench granary_silo granary_command_line)
target_include_directories(test_bench PRIVATE ${CMAKE_SOURCE_DIR}/bench)
add_dependencies(test_bench bench_settled_bed)  # its options are tested by running it

# cmake --install into a scratch prefix, then the installed programs run from there.
add_test(NAME Install.PutsProgramsSchemaStudiesAndDocsWhereAPackageWould
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
                 -DPREFIX=${CMAKE_BINARY_DIR}/install-check -P ${CMAKE_CURRENT_SOURCE_DIR}/install_check.cmake)
set_tests_properties(Install.PutsProgramsSchemaStudiesAndDocsWhereAPackageWould PROPERTIES TIMEOUT 120)
