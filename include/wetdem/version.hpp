#pragma once

// Library version. Keep in sync with project(wetdem VERSION ...) in the top-level
// CMakeLists.txt; configuring the project fails if the two disagree.

#define WETDEM_VERSION_MAJOR 0
#define WETDEM_VERSION_MINOR 1
#define WETDEM_VERSION_PATCH 0

namespace wetdem {

inline constexpr const char* version = "0.1.0";

} // namespace wetdem
