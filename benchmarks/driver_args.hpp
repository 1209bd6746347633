#pragma once
/// \file driver_args.hpp
/// The positional-argument drivers' (bench_event, event_ab) handling of options: any argument
/// that starts with '-' and is not a negative number prints the usage line; --help and -h exit 0,
/// anything else 2.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

namespace granmix::bench {

/// A driver's argument that is not what it must be. The drivers catch it (and every other
/// exception) in main, print it and exit 2: no argument reaches a computation unchecked
/// (atol/atof read "abc" as 0 and "2000x" as 2000, and a negative step count cast to unsigned
/// ran for ever).
struct ArgError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

/// `text` as an integer in [lo, hi] (all of it digits), or ArgError naming `name`.
inline long long int_arg(const char* text, const char* name, long long lo, long long hi) {
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(text, &end, 10);
  if (end == text || *end != '\0' || errno == ERANGE || v < lo || v > hi)
    throw ArgError(std::string(name) + " = '" + text + "' must be an integer in [" + std::to_string(lo) + ", " +
                   std::to_string(hi) + "]");
  return v;
}

/// `text` as a finite number in (lo, hi] (lo_open) or [lo, hi], or ArgError naming `name`.
inline double num_arg(const char* text, const char* name, double lo, double hi, bool lo_open, const char* range) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0' || !std::isfinite(v) || (lo_open ? !(v > lo) : !(v >= lo)) || !(v <= hi))
    throw ArgError(std::string(name) + " = '" + text + "' must be a number in " + range);
  return v;
}

/// The exit code when an option was given (after printing `usage`), else -1: go on.
inline int usage_exit_code(int argc, char** argv, const char* usage) {
  for (int i = 1; i < argc; ++i)
    if (argv[i][0] == '-' && !(argv[i][1] >= '0' && argv[i][1] <= '9')) {
      std::printf("usage: %s\n", usage);
      return std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0 ? 0 : 2;
    }
  return -1;
}

}  // namespace granmix::bench
