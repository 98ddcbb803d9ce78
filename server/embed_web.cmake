# Writes a header embedding the web page's files (server/web/*) as string literals with their
# content types, so granary-server serves the page from memory, from any directory.
# Usage: cmake -DWEB_DIR=<dir> -DOUT=<header> -P embed_web.cmake
cmake_minimum_required(VERSION 3.20)
include("${CMAKE_CURRENT_LIST_DIR}/embed_files.cmake")

function(web_asset_entry f out_var)
  get_filename_component(name "${f}" NAME)
  if(NOT name MATCHES "^[a-z0-9_-]+\\.(html|js|css|svg)$")
    message(FATAL_ERROR "web asset ${f}: name must be lower-case words with .html, .js, .css or .svg")
  endif()
  set(ext "${CMAKE_MATCH_1}")
  if(ext STREQUAL "html")
    set(type "text/html; charset=utf-8")
  elseif(ext STREQUAL "js")
    set(type "text/javascript; charset=utf-8")
  elseif(ext STREQUAL "css")
    set(type "text/css; charset=utf-8")
  else()
    set(type "image/svg+xml")
  endif()
  set(${out_var} "\"${name}\", \"${type}\", " PARENT_SCOPE)
endfunction()

embed_files(
  GLOB "${WEB_DIR}/*"
  WHAT "web asset"
  DELIMITER granary_web
  ENTRY web_asset_entry
  SOURCE server/web
  OUT "${OUT}"
  DECLARE "struct EmbeddedWebAsset {
    const char* name;           // file name, served at /<name> (index.html also at /)
    const char* content_type;
    const char* body;
};

inline constexpr EmbeddedWebAsset kWebAssets[] = {")
