file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  # Mesh files named by a study (server/catalog/mesh_files.hpp), read as granary run does,
  # without the service's libraries (SQLite, libcrypto: resident memory of every bench run)
  target_link_libraries(${name} PRIVATE granary_diagnosis granary_mesh_files granary_command_line)
endforeach()
