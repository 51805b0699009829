// One decimal number from text, strictly: what every reader of numbers from files and flags
// (the library CSV, the demonstration recording CSV, --state lists) accepts.
#pragma once

#include <string_view>

#include "idl/status.h"

namespace trajlib {

/// `text` as a double: an optional '+' or '-', then a decimal or exponent form ("0.5", "-1e-3");
/// not hex, not "inf" or "nan", no spaces. kInvalidArgument "'x' is not a number", "'x' is out
/// of range" (beyond a double, or below its smallest) or "'x' is not finite".
StatusOr<double> ParseFiniteNumber(std::string_view text);

}  // namespace trajlib
