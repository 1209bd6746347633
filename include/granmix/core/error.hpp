#pragma once
/// \file error.hpp
/// Error types shared by every module.
#include <stdexcept>
#include <string>

namespace granmix::core {

/// Bad input from the user (a scene key out of range, an impossible mixture, a malformed file).
/// The CLI maps it to exit status 2; the message names the field, the value and the allowed range.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

/// A run that cannot go on for a physical or numerical reason (collapse, overlap, NaN).
/// The CLI maps it to exit status 3 after writing what output it has.
class RunError : public std::runtime_error {
 public:
  explicit RunError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace granmix::core
