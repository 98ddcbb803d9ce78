# Installs the build into PREFIX and checks the layout a package would have, then runs the
# installed programs' --version. Usage: cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DPREFIX=... -P install_check.cmake
file(REMOVE_RECURSE ${PREFIX})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${PREFIX}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc}):\n${out}${err}")
endif()

file(GLOB migrations RELATIVE ${SOURCE_DIR} ${SOURCE_DIR}/schema/migrations/*.sql)
file(GLOB studies RELATIVE ${SOURCE_DIR}/studies ${SOURCE_DIR}/studies/*.json)
if(NOT migrations OR NOT studies)
  message(FATAL_ERROR "no migrations or studies in ${SOURCE_DIR}")
endif()
set(expected bin/granary bin/granary-server bin/granary-worker
             share/granary/schema/study-format.md share/granary/schema/study.schema.json
             share/doc/granary/README.md share/doc/granary/API.md share/doc/granary/LICENSE
             share/granary/slurm/granary-workers.sbatch)
foreach(m ${migrations})
  list(APPEND expected share/granary/${m})
endforeach()
foreach(s ${studies})
  list(APPEND expected share/granary/studies/${s})
endforeach()
foreach(f ${expected})
  if(NOT EXISTS ${PREFIX}/${f})
    message(FATAL_ERROR "not installed: ${PREFIX}/${f}")
  endif()
endforeach()
# Test-only programs stay out of the package.
if(EXISTS ${PREFIX}/bin/granary-worker-fake)
  message(FATAL_ERROR "the test worker was installed")
endif()

foreach(program granary granary-server granary-worker)
  execute_process(COMMAND ${PREFIX}/bin/${program} --version RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT rc EQUAL 0 OR NOT out MATCHES "^${program} [0-9]+\\.[0-9]+\\.[0-9]+ \\(commit ([0-9a-f]+|unknown)\\)$")
    message(FATAL_ERROR "${PREFIX}/bin/${program} --version: exit ${rc}, '${out}' ${err}")
  endif()
endforeach()
file(REMOVE_RECURSE ${PREFIX})
