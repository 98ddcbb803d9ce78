# Writes a header embedding schema/migrations/NNN_name.sql as string literals, so the
# binaries carry their schema and run from any directory.
# Usage: cmake -DSQL_DIR=<dir> -DOUT=<header> -P embed_migrations.cmake
cmake_minimum_required(VERSION 3.20)
include("${CMAKE_CURRENT_LIST_DIR}/embed_files.cmake")

set(seen "")
function(migration_entry f out_var)
  get_filename_component(name "${f}" NAME_WE)
  if(NOT name MATCHES "^([0-9]+)_[A-Za-z0-9_]+$")
    message(FATAL_ERROR "migration ${f}: name must be NNN_words.sql")
  endif()
  math(EXPR version "${CMAKE_MATCH_1}")
  if(version IN_LIST seen)
    message(FATAL_ERROR "migration version ${version} appears twice")
  endif()
  list(APPEND seen ${version})
  set(seen "${seen}" PARENT_SCOPE)   # embed_files' scope, where the next call reads it
  set(${out_var} "${version}, \"${name}\", " PARENT_SCOPE)
endfunction()

embed_files(
  GLOB "${SQL_DIR}/*.sql"
  WHAT migration
  DELIMITER granary_sql
  ENTRY migration_entry
  SOURCE schema/migrations
  OUT "${OUT}"
  DECLARE "struct EmbeddedMigration {
    int version;
    const char* name;
    const char* sql;
};

inline constexpr EmbeddedMigration kMigrations[] = {")
