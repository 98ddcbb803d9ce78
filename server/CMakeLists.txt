# The service: SQLite store, queue, worker, HTTP API; granary-server and granary-worker.
get_filename_component(GRANARY_ROOT ${CMAKE_CURRENT_SOURCE_DIR} DIRECTORY)

# cpp-httplib: a CMake package where one exists; else Debian's compiled library, through
# pkg-config when present (its Cflags carry the feature macros the library was built with,
# which the header must match), or found directly with those same macros.
find_package(httplib CONFIG QUIET)
if(TARGET httplib::httplib)
  set(GRANARY_HTTPLIB httplib::httplib)
else()
  find_package(PkgConfig QUIET)
  if(PKG_CONFIG_FOUND)
    pkg_check_modules(CPP_HTTPLIB QUIET IMPORTED_TARGET cpp-httplib)
  endif()
  if(TARGET PkgConfig::CPP_HTTPLIB)
    set(GRANARY_HTTPLIB PkgConfig::CPP_HTTPLIB)
  else()
    find_path(HTTPLIB_INCLUDE_DIR httplib.h REQUIRED)
    find_library(HTTPLIB_LIBRARY cpp-httplib REQUIRED)
    add_library(granary_httplib INTERFACE)
    target_include_directories(granary_httplib INTERFACE ${HTTPLIB_INCLUDE_DIR})
    target_link_libraries(granary_httplib INTERFACE ${HTTPLIB_LIBRARY} Threads::Threads)
    target_compile_definitions(granary_httplib INTERFACE CPPHTTPLIB_OPENSSL_SUPPORT CPPHTTPLIB_ZLIB_SUPPORT
                                                         CPPHTTPLIB_BROTLI_SUPPORT)
    set(GRANARY_HTTPLIB granary_httplib)
  endif()
endif()
find_package(OpenSSL REQUIRED)   # random lease tokens (SHA-256: common/sha256.cpp)

# Migrations are compiled in (see embed_migrations.cmake).
file(GLOB MIGRATION_FILES CONFIGURE_DEPENDS ${GRANARY_ROOT}/schema/migrations/*.sql)
set(MIGRATIONS_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/granary_migrations.hpp)
add_custom_command(
  OUTPUT ${MIGRATIONS_HEADER}
  COMMAND ${CMAKE_COMMAND} -DSQL_DIR=${GRANARY_ROOT}/schema/migrations -DOUT=${MIGRATIONS_HEADER}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_migrations.cmake
  DEPENDS ${MIGRATION_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_migrations.cmake
          ${CMAKE_CURRENT_SOURCE_DIR}/embed_files.cmake
  COMMENT "Embedding schema migrations"
  VERBATIM)

# The web page's files are compiled in too (see embed_web.cmake).
file(GLOB WEB_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/*)
set(WEB_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/granary_web_assets.hpp)
add_custom_command(
  OUTPUT ${WEB_HEADER}
  COMMAND ${CMAKE_COMMAND} -DWEB_DIR=${CMAKE_CURRENT_SOURCE_DIR}/web -DOUT=${WEB_HEADER}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  DEPENDS ${WEB_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake ${CMAKE_CURRENT_SOURCE_DIR}/embed_files.cmake
  COMMENT "Embedding the web page"
  VERBATIM)

# Every folder of server/ (server/README.md says what lives where), the programs' mains aside.
file(GLOB SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cpp)
list(FILTER SERVER_SOURCES EXCLUDE REGEX ".*_main\\.cpp$")
# Mesh files read and checked (SHA-256 included) without SQLite or libcrypto: for the bench
# programs, which read the meshes a study names as granary run does, without the service.
set(MESH_FILES_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/catalog/mesh_content.cpp
                       ${CMAKE_CURRENT_SOURCE_DIR}/catalog/mesh_files.cpp ${CMAKE_CURRENT_SOURCE_DIR}/common/sha256.cpp)
list(REMOVE_ITEM SERVER_SOURCES ${MESH_FILES_SOURCES})
add_library(granary_mesh_files STATIC ${MESH_FILES_SOURCES})
target_include_directories(granary_mesh_files PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(granary_mesh_files PUBLIC granary_silo nlohmann_json::nlohmann_json)
add_library(granary_server STATIC ${SERVER_SOURCES} ${MIGRATIONS_HEADER} ${WEB_HEADER})
target_include_directories(granary_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                          PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(granary_server PUBLIC granary_mesh_files granary_diagnosis SQLite::SQLite3 nlohmann_json::nlohmann_json
                                            Threads::Threads ${GRANARY_HTTPLIB} OpenSSL::Crypto
                                            granary_command_line)

# PNG renderings of the plots (svg_png.cpp): librsvg and cairo, through pkg-config for their
# headers; the library itself is loaded at the first rendering (dlopen), not linked.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBRSVG REQUIRED IMPORTED_TARGET librsvg-2.0)
target_include_directories(granary_server PRIVATE ${LIBRSVG_INCLUDE_DIRS})
target_link_libraries(granary_server PRIVATE ${CMAKE_DL_LIBS})

add_executable(granary-server server_main.cpp)
target_link_libraries(granary-server PRIVATE granary_server)
add_executable(granary-worker worker_main.cpp)
target_link_libraries(granary-worker PRIVATE granary_server)

