# Minimal downstream project used by the consumer_* tests.
#
#   -DWETDEM_CONSUMER_MODE=find_package      find an installed wetdem package
#   -DWETDEM_CONSUMER_MODE=add_subdirectory  build wetdem from WETDEM_SOURCE_DIR
cmake_minimum_required(VERSION 3.21)
project(wetdem_consumer LANGUAGES CXX)

set(WETDEM_CONSUMER_MODE "find_package" CACHE STRING "How to obtain wetdem")
set_property(CACHE WETDEM_CONSUMER_MODE PROPERTY STRINGS find_package add_subdirectory)

if(WETDEM_CONSUMER_MODE STREQUAL "find_package")
  find_package(wetdem 0.1 REQUIRED)
  message(STATUS "wetdem package found in ${wetdem_DIR}")
  if(NOT TARGET Eigen3::Eigen)
    message(FATAL_ERROR "find_package(wetdem) did not bring in its Eigen3 dependency")
  endif()
elseif(WETDEM_CONSUMER_MODE STREQUAL "add_subdirectory")
  set(WETDEM_SOURCE_DIR "" CACHE PATH "wetdem source tree")
  if(NOT EXISTS "${WETDEM_SOURCE_DIR}/CMakeLists.txt")
    message(FATAL_ERROR "WETDEM_SOURCE_DIR='${WETDEM_SOURCE_DIR}' is not a wetdem source tree")
  endif()
  add_subdirectory("${WETDEM_SOURCE_DIR}" wetdem_build)

  # As a subproject, wetdem must not add its tests, benchmarks or examples.
  foreach(target IN ITEMS wetdem_tests wetdem_bench_contact wetdem_warnings)
    if(TARGET ${target})
      message(FATAL_ERROR "wetdem defined target '${target}' when used via add_subdirectory")
    endif()
  endforeach()
  get_property(wetdem_subdirs DIRECTORY "${WETDEM_SOURCE_DIR}" PROPERTY SUBDIRECTORIES)
  if(wetdem_subdirs)
    message(FATAL_ERROR "wetdem added subdirectories when used via add_subdirectory: "
                        "${wetdem_subdirs}")
  endif()
else()
  message(FATAL_ERROR "Unknown WETDEM_CONSUMER_MODE '${WETDEM_CONSUMER_MODE}'")
endif()

if(NOT TARGET wetdem::wetdem)
  message(FATAL_ERROR "target wetdem::wetdem is not defined")
endif()

add_executable(wetdem_consumer main.cpp)
target_link_libraries(wetdem_consumer PRIVATE wetdem::wetdem)

# Tell run_consumer.cmake where the executable ended up.
file(GENERATE OUTPUT "${CMAKE_BINARY_DIR}/consumer_exe_$<CONFIG>.txt"
     CONTENT "$<TARGET_FILE:wetdem_consumer>")
