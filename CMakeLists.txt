cmake_minimum_required(VERSION 3.20)
project(granary VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# -O3 without -ffast-math: results must stay bit-reproducible and IEEE-exact.
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
add_compile_options(-Wall -Wextra -Wpedantic)

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)

# Engine version (git hash) for provenance.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE GRANARY_GIT_HASH OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT GRANARY_GIT_HASH)
  set(GRANARY_GIT_HASH "unknown")
endif()
# Only command_line/version.cpp sees it: a new commit recompiles one file.

enable_testing()
add_subdirectory(command_line)
add_subdirectory(engine)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(bench)
add_subdirectory(tests)

# cmake --install: the three programs, the schema and the studies, the docs, as a package lays
# them out (tests/install_check.cmake checks it).
include(GNUInstallDirs)
install(TARGETS granary granary-server granary-worker RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY schema/ DESTINATION ${CMAKE_INSTALL_DATADIR}/granary/schema)
install(DIRECTORY studies/ DESTINATION ${CMAKE_INSTALL_DATADIR}/granary/studies)
install(FILES README.md server/API.md LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/granary)
install(PROGRAMS scripts/slurm/granary-workers.sbatch DESTINATION ${CMAKE_INSTALL_DATADIR}/granary/slurm)
