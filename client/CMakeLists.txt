# Owned by the service work (issue 4): the granary CLI.
file(GLOB CLIENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(granary ${CLIENT_SOURCES})
target_link_libraries(granary PRIVATE granary_server)
