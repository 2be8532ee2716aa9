#pragma once
// One error policy for the whole engine: exceptions derived from rescan::Error.
// Each message names the function or file and the bad value, so the CLI can print it on one line.
#include <stdexcept>
#include <string>

namespace rescan {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Bad input data: a malformed or inconsistent file, a missing file, an unreadable folder.
// The CLI maps it to exit code 2. The message starts with the file path where there is one.
struct IoError : Error {
  using Error::Error;
};

// A caller passed a value outside a function's contract (negative radius, mismatched sizes...).
// Exit code 2 from the CLI.
struct InvalidArgument : Error {
  using Error::Error;
};

// A Vulkan call failed or no usable device exists. Exit code 1 from the CLI.
struct GpuError : Error {
  using Error::Error;
};

}  // namespace rescan
