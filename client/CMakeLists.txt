# The granary CLI (local database or a granary-server), on the service library.
file(GLOB CLIENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(granary ${CLIENT_SOURCES})
target_link_libraries(granary PRIVATE granary_server)
