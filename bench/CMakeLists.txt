file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  # granary_server for mesh files named by a study (server/catalog/mesh_files.hpp), read as granary run does
  target_link_libraries(${name} PRIVATE granary_diagnosis granary_server granary_command_line)
endforeach()
