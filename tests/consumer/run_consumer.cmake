# Configure, build and run the consumer project in tests/consumer.
#
#   cmake -DWETDEM_SOURCE_DIR=<src> -DBINARY_DIR=<dir> -DMODE=find_package|add_subdirectory
#         [-DCXX_COMPILER=<c++>] [-DGENERATOR=<gen>] [-DMAKE_PROGRAM=<make>]
#         [-DBUILD_TYPE=<cfg>] -P run_consumer.cmake
#
# find_package:     wetdem is configured (tests/bench/examples OFF), built and
#                   installed into <dir>/prefix, then the consumer finds it there.
# add_subdirectory: the consumer pulls in <src> with add_subdirectory().
cmake_minimum_required(VERSION 3.21)

foreach(var IN ITEMS WETDEM_SOURCE_DIR BINARY_DIR MODE)
  if(NOT DEFINED ${var} OR "${${var}}" STREQUAL "")
    message(FATAL_ERROR "run_consumer.cmake: -D${var}=... is required")
  endif()
endforeach()
if(NOT MODE MATCHES "^(find_package|add_subdirectory)$")
  message(FATAL_ERROR "run_consumer.cmake: MODE must be find_package or add_subdirectory, got '${MODE}'")
endif()
if(NOT BUILD_TYPE)
  set(BUILD_TYPE Release)
endif()

set(consumer_src "${CMAKE_CURRENT_LIST_DIR}")
set(prefix "${BINARY_DIR}/prefix")
set(wetdem_build "${BINARY_DIR}/wetdem-build")
set(consumer_build "${BINARY_DIR}/${MODE}-build")

set(configure_args "-DCMAKE_BUILD_TYPE=${BUILD_TYPE}")
if(GENERATOR)
  list(APPEND configure_args -G "${GENERATOR}")
endif()
if(MAKE_PROGRAM)
  list(APPEND configure_args "-DCMAKE_MAKE_PROGRAM=${MAKE_PROGRAM}")
endif()
if(CXX_COMPILER)
  list(APPEND configure_args "-DCMAKE_CXX_COMPILER=${CXX_COMPILER}")
endif()

# Run a command; on failure print the command and its output and stop.
function(run_step description)
  message(STATUS "[${MODE}] ${description}")
  execute_process(COMMAND ${ARGN}
                  RESULT_VARIABLE result
                  OUTPUT_VARIABLE output
                  ERROR_VARIABLE output)
  if(NOT result EQUAL 0)
    string(REPLACE ";" " " command "${ARGN}")
    message(FATAL_ERROR "[${MODE}] ${description} failed (${result})\n"
                        "command: ${command}\n${output}")
  endif()
endfunction()

if(MODE STREQUAL "find_package")
  file(REMOVE_RECURSE "${prefix}" "${wetdem_build}" "${consumer_build}")

  run_step("configure wetdem"
    "${CMAKE_COMMAND}" -S "${WETDEM_SOURCE_DIR}" -B "${wetdem_build}" ${configure_args}
    "-DCMAKE_INSTALL_PREFIX=${prefix}"
    -DWETDEM_BUILD_TESTS=OFF -DWETDEM_BUILD_BENCHMARKS=OFF -DWETDEM_BUILD_EXAMPLES=OFF)
  run_step("build wetdem" "${CMAKE_COMMAND}" --build "${wetdem_build}" --config "${BUILD_TYPE}")
  run_step("install wetdem"
    "${CMAKE_COMMAND}" --install "${wetdem_build}" --config "${BUILD_TYPE}" --prefix "${prefix}")

  foreach(file IN ITEMS include/wetdem/version.hpp
                        share/cmake/wetdem/wetdemConfig.cmake
                        share/cmake/wetdem/wetdemConfigVersion.cmake
                        share/cmake/wetdem/wetdemTargets.cmake)
    if(NOT EXISTS "${prefix}/${file}")
      message(FATAL_ERROR "[${MODE}] installed tree lacks ${file}")
    endif()
  endforeach()

  run_step("configure consumer"
    "${CMAKE_COMMAND}" -S "${consumer_src}" -B "${consumer_build}" ${configure_args}
    -DWETDEM_CONSUMER_MODE=find_package "-DCMAKE_PREFIX_PATH=${prefix}"
    -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF)

  # Make sure the package came from our prefix and not from somewhere else.
  file(STRINGS "${consumer_build}/CMakeCache.txt" wetdem_dir_line REGEX "^wetdem_DIR:")
  string(REGEX REPLACE "^wetdem_DIR:[A-Z]+=" "" wetdem_dir "${wetdem_dir_line}")
  file(REAL_PATH "${wetdem_dir}" wetdem_dir)
  file(REAL_PATH "${prefix}" real_prefix)
  string(FIND "${wetdem_dir}/" "${real_prefix}/" pos)
  if(NOT pos EQUAL 0)
    message(FATAL_ERROR "[${MODE}] consumer used wetdem from '${wetdem_dir}', not from '${prefix}'")
  endif()
else()
  file(REMOVE_RECURSE "${consumer_build}")

  run_step("configure consumer"
    "${CMAKE_COMMAND}" -S "${consumer_src}" -B "${consumer_build}" ${configure_args}
    -DWETDEM_CONSUMER_MODE=add_subdirectory "-DWETDEM_SOURCE_DIR=${WETDEM_SOURCE_DIR}")
endif()

run_step("build consumer" "${CMAKE_COMMAND}" --build "${consumer_build}" --config "${BUILD_TYPE}")

set(exe_file "${consumer_build}/consumer_exe_${BUILD_TYPE}.txt")
if(NOT EXISTS "${exe_file}")
  message(FATAL_ERROR "[${MODE}] ${exe_file} was not generated")
endif()
file(READ "${exe_file}" consumer_exe)
run_step("run consumer" "${consumer_exe}")

message(STATUS "[${MODE}] OK")
