# The one option parser of every Granary program (granary, granary-server, granary-worker and
# the bench programs): CLI11 with Granary's conventions, and the version they print.
find_package(CLI11 REQUIRED)
add_library(granary_command_line STATIC command_line.cpp version.cpp)
target_include_directories(granary_command_line PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(granary_command_line PUBLIC CLI11::CLI11)
# Only version.cpp sees the commit: a new commit recompiles one file.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/version.cpp PROPERTIES
                            COMPILE_DEFINITIONS "GRANARY_GIT_HASH=\"${GRANARY_GIT_HASH}\";GRANARY_VERSION=\"${PROJECT_VERSION}\"")
