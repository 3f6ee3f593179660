// SPDX-License-Identifier: GPL-3.0-or-later
// Errors raised by the C++ core. The C ABI (cpp/capi) catches every exception
// and turns it into a status code plus a thread-local message; nothing here
// ever crosses the ABI as an exception.
#pragma once

#include <stdexcept>
#include <string>

namespace skinkit {

// A precondition of a public function was violated by its caller: wrong
// sizes, out-of-range indices, NaN or negative weights, singular matrices.
// The message names the offending argument, as the Python API spells it.
class InvalidArgument : public std::invalid_argument {
 public:
  explicit InvalidArgument(const std::string& what) : std::invalid_argument(what) {}
};

}  // namespace skinkit
