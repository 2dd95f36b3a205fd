# Unit tests (Catch2 v2 or v3) and packaging tests for wetdem.

find_package(Catch2 REQUIRED)

# Two executables: wetdem_tests (tests/test_*.cpp) and wetdem_stability_tests
# (tests/stability_*.cpp, the hard cases; ctest label "stability", so that
# `ctest -L stability` runs them alone with any Catch2 version).
file(GLOB WETDEM_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
file(GLOB WETDEM_STABILITY_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/stability_*.cpp")

message(STATUS "wetdem: using Catch2 ${Catch2_VERSION}")

# Catch2's package config puts its directory (which holds Catch.cmake) on
# CMAKE_MODULE_PATH; fall back to Catch2_DIR explicitly in case it did not.
include(Catch OPTIONAL RESULT_VARIABLE WETDEM_CATCH_MODULE)
if(NOT WETDEM_CATCH_MODULE AND EXISTS "${Catch2_DIR}/Catch.cmake")
  list(APPEND CMAKE_MODULE_PATH "${Catch2_DIR}")
  include(Catch OPTIONAL RESULT_VARIABLE WETDEM_CATCH_MODULE)
endif()

# Newer Catch.cmake versions can turn test tags into ctest labels; older ones
# (including Catch2 2.13) do not know the option.
set(WETDEM_CATCH_DISCOVER_ARGS "")
if(WETDEM_CATCH_MODULE)
  file(READ "${WETDEM_CATCH_MODULE}" WETDEM_CATCH_MODULE_TEXT)
  string(FIND "${WETDEM_CATCH_MODULE_TEXT}" "ADD_TAGS_AS_LABELS" WETDEM_CATCH_HAS_TAG_LABELS)
  if(NOT WETDEM_CATCH_HAS_TAG_LABELS EQUAL -1)
    list(APPEND WETDEM_CATCH_DISCOVER_ARGS ADD_TAGS_AS_LABELS)
  endif()
endif()

# wetdem_catch_tests(target label sources...): a Catch2 test executable whose
# cases are registered with ctest one by one (label may be empty).
function(wetdem_catch_tests target label)
  add_executable(${target} main.cpp ${ARGN})
  target_link_libraries(${target} PRIVATE wetdem::wetdem wetdem_warnings)
  # Catch2 v3 ships main() in Catch2::Catch2WithMain and splits its headers;
  # v2 is a single header and main() comes from tests/main.cpp. Exactly one of
  # WETDEM_CATCH2 / WETDEM_CATCH3 is defined so that main.cpp and
  # catch_compat.hpp agree with the library that is actually linked.
  if(Catch2_VERSION VERSION_GREATER_EQUAL 3)
    target_link_libraries(${target} PRIVATE Catch2::Catch2WithMain)
    target_compile_definitions(${target} PRIVATE WETDEM_CATCH3)
  else()
    target_link_libraries(${target} PRIVATE Catch2::Catch2)
    target_compile_definitions(${target} PRIVATE WETDEM_CATCH2)
  endif()
  set(props "")
  if(label)
    set(props PROPERTIES LABELS ${label})
  endif()
  if(WETDEM_CATCH_MODULE)
    catch_discover_tests(${target} ${WETDEM_CATCH_DISCOVER_ARGS} ${props})
  else()
    message(WARNING "wetdem: Catch.cmake not found; registering ${target} as a single test")
    add_test(NAME ${target} COMMAND ${target})
    if(label)
      set_tests_properties(${target} PROPERTIES LABELS ${label})
    endif()
  endif()
endfunction()

wetdem_catch_tests(wetdem_tests "" ${WETDEM_TEST_SOURCES})
if(WETDEM_STABILITY_SOURCES)
  wetdem_catch_tests(wetdem_stability_tests stability ${WETDEM_STABILITY_SOURCES})
endif()

# ---------------------------------------------------------------------------
# Consumer tests: use wetdem from a separate project via find_package (after
# installing it into a scratch prefix) and via add_subdirectory.
# ---------------------------------------------------------------------------
set(WETDEM_CONSUMER_ARGS
  "-DWETDEM_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
  "-DBINARY_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer"
  "-DCXX_COMPILER=${CMAKE_CXX_COMPILER}"
  "-DGENERATOR=${CMAKE_GENERATOR}")
if(CMAKE_MAKE_PROGRAM)
  list(APPEND WETDEM_CONSUMER_ARGS "-DMAKE_PROGRAM=${CMAKE_MAKE_PROGRAM}")
endif()

foreach(mode IN ITEMS find_package add_subdirectory)
  add_test(NAME consumer_${mode}
           COMMAND "${CMAKE_COMMAND}" ${WETDEM_CONSUMER_ARGS}
                   "-DMODE=${mode}" "-DBUILD_TYPE=$<CONFIG>"
                   -P "${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake")
  set_tests_properties(consumer_${mode} PROPERTIES LABELS consumer TIMEOUT 300)
endforeach()

# The split-bottom example end to end (needs the examples).
if(WETDEM_BUILD_EXAMPLES)
  add_test(NAME split_bottom_quick_and_resume
           COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/split_bottom_quick.sh"
                   "$<TARGET_FILE:wetdem_split_bottom>")
  set_tests_properties(split_bottom_quick_and_resume PROPERTIES LABELS "example" TIMEOUT 900)
  add_test(NAME split_bottom_bad_input
           COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/split_bottom_bad_input.sh"
                   "$<TARGET_FILE:wetdem_split_bottom>")
  set_tests_properties(split_bottom_bad_input PROPERTIES LABELS "example" TIMEOUT 300)
endif()
