# Owned by the service work (issue 4): store, queue, worker, HTTP.
file(GLOB SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER SERVER_SOURCES EXCLUDE REGEX ".*_main\\.cpp$")
if(SERVER_SOURCES)
  add_library(granary_server STATIC ${SERVER_SOURCES})
  target_include_directories(granary_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(granary_server PUBLIC granary_silo SQLite::SQLite3 nlohmann_json::nlohmann_json Threads::Threads)
endif()
