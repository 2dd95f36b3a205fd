# One executable per examples/<stem>.cpp, named wetdem_<stem>. The example drivers parse their
# command line and configuration files with CLI11 (Debian: libcli11-dev); the library itself
# does not depend on it.

find_package(CLI11 CONFIG REQUIRED)

file(GLOB WETDEM_EXAMPLE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")

foreach(source IN LISTS WETDEM_EXAMPLE_SOURCES)
  get_filename_component(stem "${source}" NAME_WLE)
  add_executable(wetdem_${stem} "${source}")
  target_link_libraries(wetdem_${stem} PRIVATE wetdem::wetdem wetdem_warnings CLI11::CLI11)
endforeach()
