#pragma once
/// \file driver_args.hpp
/// The positional-argument drivers' (bench_event, event_ab) handling of options: any argument
/// that starts with '-' and is not a negative number prints the usage line; --help and -h exit 0,
/// anything else 2.
#include <cstdio>
#include <cstring>

namespace granmix::bench {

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
