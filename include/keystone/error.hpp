// One error type for everything a user can get wrong: a missing, corrupt or
// unsupported file, images that do not fit together, parameters out of range.
// The command line reports it as one line and exits with code 2; any other
// exception is an internal error (exit code 1).
#pragma once

#include <stdexcept>
#include <string>

namespace keystone {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws InputError(message) unless condition holds.
inline void require(bool condition, const std::string& message) {
  if (!condition) throw InputError(message);
}

}  // namespace keystone
