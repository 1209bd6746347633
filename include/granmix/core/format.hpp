#pragma once
/// \file format.hpp
/// Numbers as messages and tables print them: the stream's general format (%g) with a given
/// number of significant digits, so 0.1 prints as "0.1" and 1e-300 as "1e-300", and nan, inf and
/// -inf as such. Every module's error messages and text output format numbers through it.
#include <iomanip>
#include <sstream>
#include <string>

namespace granmix::core {

/// v with `digits` significant digits (%g style: no trailing zeros, an exponent where shorter).
inline std::string format_number(double v, int digits = 6) {
  std::ostringstream s;
  s << std::setprecision(digits) << v;
  return s.str();
}

}  // namespace granmix::core
