#include "idl/parse_number.h"

#include <charconv>
#include <cmath>
#include <string>
#include <system_error>

namespace trajlib {

StatusOr<double> ParseFiniteNumber(std::string_view text) {
  std::string quoted(1, '\'');  // (not "'" + ...: GCC 12 warns falsely, -Wrestrict)
  quoted.append(text).push_back('\'');
  std::string_view digits = text;
  const bool plus = !digits.empty() && digits.front() == '+';
  if (plus) digits.remove_prefix(1);  // from_chars takes '-' only
  if (digits.empty() || (plus && (digits.front() == '+' || digits.front() == '-'))) {
    return Status::InvalidArgument(quoted + " is not a number");
  }
  double v = 0;
  const char* end = digits.data() + digits.size();
  const auto [ptr, ec] = std::from_chars(digits.data(), end, v, std::chars_format::general);
  if (ec == std::errc::result_out_of_range && ptr == end) {
    return Status::InvalidArgument(quoted + " is out of range");
  }
  if (ec != std::errc() || ptr != end) return Status::InvalidArgument(quoted + " is not a number");
  if (!std::isfinite(v)) return Status::InvalidArgument(quoted + " is not finite");
  return v;
}

}  // namespace trajlib
