#pragma once
/// \file format.hpp
/// Numbers as messages and tables print them: the stream's general format (%g) with a given
/// number of significant digits, so 0.1 prints as "0.1" and 1e-300 as "1e-300", inf and -inf as
/// such, and a NaN as "nan" or "-nan" (its sign bit). The modules' messages and tables use it, except
/// where a format of its own is needed (TOML floats in io/scene.cpp, JSON's every digit).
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
