# Run by ctest after the GoogleTest executables' discovered tests are added (their
# <executable>_TESTS lists): labels each test as tests/test_labels.cmake says and adds
# Tests.EveryTestCarriesOneOfTheFourLabels, which fails naming every test left without one.
# Set by the including file: GRANARY_TEST_EXECUTABLES ("<executable>=<label or empty>" each),
# GRANARY_CMAKE (the cmake program), GRANARY_TESTS_SOURCE_DIR.
include(${GRANARY_TESTS_SOURCE_DIR}/test_labels.cmake)
set(unlabelled "")
foreach(entry IN LISTS GRANARY_TEST_EXECUTABLES)
  string(REGEX REPLACE "=.*" "" executable "${entry}")
  string(REGEX REPLACE "^[^=]*=" "" executable_label "${entry}")
  if(NOT DEFINED ${executable}_TESTS)
    continue()   # not built: ctest lists <executable>_NOT_BUILT instead
  endif()
  foreach(test IN LISTS ${executable}_TESTS)
    string(REGEX REPLACE "\\..*" "" suite "${test}")
    string(REGEX REPLACE "^.*/" "" suite "${suite}")
    if(DEFINED GRANARY_LABEL_OF_${suite})
      set(label ${GRANARY_LABEL_OF_${suite}})
    else()
      set(label "${executable_label}")
    endif()
    if(label STREQUAL "")
      list(APPEND unlabelled "${executable}: ${test}")
    else()
      set_tests_properties("${test}" PROPERTIES LABELS ${label})
    endif()
  endforeach()
endforeach()
add_test(Tests.EveryTestCarriesOneOfTheFourLabels "${GRANARY_CMAKE}" -P
         "${GRANARY_TESTS_SOURCE_DIR}/check_test_labels.cmake" ${unlabelled})
set_tests_properties(Tests.EveryTestCarriesOneOfTheFourLabels PROPERTIES LABELS unit)
