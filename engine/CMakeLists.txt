# Four layers, each a library; data flows dem <- silo <- diagnosis, analysis is standalone
# (silo and diagnosis use it).
file(GLOB DEM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dem/*.cpp)
add_library(granary_dem STATIC ${DEM_SOURCES})
target_include_directories(granary_dem PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(granary_dem PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX)
# sqrt as one instruction (scalar or packed) rather than a call that may set errno: the same
# values, and the contact kernel's lanes (dem/lanes.hpp) vectorize. -Wno-psabi: the packs are
# passed only between inlined functions.
target_compile_options(granary_dem PRIVATE -fno-math-errno -Wno-psabi)
# No contraction of a * b + c into one fused multiply-add, which rounds once where the source
# rounds twice: the kernel's AVX-512 build has FMA, and each of its widths must give the bits of
# the one-contact kernel. PUBLIC: the kernel's templates are compiled where they are included.
target_compile_options(granary_dem PUBLIC -ffp-contract=off)

file(GLOB ANALYSIS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/analysis/*.cpp)
add_library(granary_analysis STATIC ${ANALYSIS_SOURCES})
target_include_directories(granary_analysis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(granary_analysis PUBLIC nlohmann_json::nlohmann_json)

file(GLOB SILO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/silo/*.cpp)
add_library(granary_silo STATIC ${SILO_SOURCES})
target_include_directories(granary_silo PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(granary_silo PUBLIC granary_dem granary_analysis nlohmann_json::nlohmann_json)

# Measured data in, cause out: compares silo runs with lab data and fits candidate causes.
file(GLOB DIAGNOSIS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/diagnosis/*.cpp)
add_library(granary_diagnosis STATIC ${DIAGNOSIS_SOURCES})
target_include_directories(granary_diagnosis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(granary_diagnosis PUBLIC granary_silo granary_analysis nlohmann_json::nlohmann_json)

# The engine's build identity (silo/engine_identity.hpp), regenerated when a source it covers
# changes; the output is rewritten only when the identity does.
file(GLOB IDENTITY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dem/*.?pp
     ${CMAKE_CURRENT_SOURCE_DIR}/silo/*.?pp ${CMAKE_CURRENT_SOURCE_DIR}/analysis/*.?pp)
string(TOUPPER "${CMAKE_BUILD_TYPE}" IDENTITY_BUILD_TYPE)
set(IDENTITY_CPP ${CMAKE_CURRENT_BINARY_DIR}/engine_identity.cpp)
add_custom_command(
  OUTPUT ${IDENTITY_CPP}
  COMMAND ${CMAKE_COMMAND} -DENGINE_DIR=${CMAKE_CURRENT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
          "-DCOMPILER=${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
          "-DFLAGS=${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${IDENTITY_BUILD_TYPE}}" -DOUT=${IDENTITY_CPP}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/physics_identity.cmake
  DEPENDS ${IDENTITY_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt ${CMAKE_CURRENT_SOURCE_DIR}/physics_identity.cmake
  COMMENT "engine build identity" VERBATIM)
target_sources(granary_silo PRIVATE ${IDENTITY_CPP})
