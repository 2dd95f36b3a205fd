#pragma once
/// \file detail/validate.hpp
/// Parameter checks that name the parameter, its value and the valid range.

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace wetdem::detail {

template <class T> [[noreturn]] void invalid(const char* name, T value, const char* range) {
  std::ostringstream msg;
  msg.precision(17);
  msg << "wetdem: parameter '" << name << "' = " << value << " is invalid; valid range: " << range;
  throw std::invalid_argument(msg.str());
}

template <class T> void require_positive(const char* name, T value) {
  if (!(value > T(0)) || !std::isfinite(value))
    invalid(name, value, "finite and > 0");
}

template <class T> void require_non_negative(const char* name, T value) {
  if (!(value >= T(0)) || !std::isfinite(value))
    invalid(name, value, "finite and >= 0");
}

template <class T> void require_finite(const char* name, T value) {
  if (!std::isfinite(value))
    invalid(name, value, "finite");
}

template <class T> void require_in(const char* name, T value, T lo, T hi, const char* range) {
  if (!(value >= lo && value < hi))
    invalid(name, value, range);
}

} // namespace wetdem::detail
