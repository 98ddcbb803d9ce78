# cmake -P check_test_labels.cmake [TEST...]: fails naming the tests given, which have no label
# (tests/label_discovered_tests.cmake passes them).
if(CMAKE_ARGC GREATER 3)
  set(unlabelled "")
  math(EXPR last "${CMAKE_ARGC} - 1")
  foreach(i RANGE 3 ${last})
    string(APPEND unlabelled "\n  ${CMAKE_ARGV${i}}")
  endforeach()
  message(FATAL_ERROR "tests without a label (list their suite in tests/test_labels.cmake):${unlabelled}")
endif()
