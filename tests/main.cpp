// Test runner entry point.
//
// Catch2 v2: this translation unit provides main().
// Catch2 v3: main() comes from Catch2::Catch2WithMain and this file is empty.
// The condition mirrors the one in catch_compat.hpp.

#if !(defined(WETDEM_CATCH3) || (!defined(WETDEM_CATCH2) && __has_include(<catch2/catch_all.hpp>)))
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>
#endif
