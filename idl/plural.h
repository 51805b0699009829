// Counted nouns in messages: "1 trajectory", "3 trajectories", "0 plans". Every program's lines
// (the clients', the server's log, the experiments') count things through this one helper.
#pragma once

#include <concepts>
#include <string>
#include <string_view>

namespace trajlib {

/// `n` and the noun: `singular` when n is 1, else `plural`; e.g. Plural(3, "trajectory",
/// "trajectories") is "3 trajectories". Allocates the returned string (not for a hot path).
inline std::string Plural(std::integral auto n, std::string_view singular,
                          std::string_view plural) {
  std::string s = std::to_string(n);
  s.push_back(' ');
  s.append(n == 1 ? singular : plural);
  return s;
}

/// The same for a noun whose plural adds "s": Plural(1, "plan") is "1 plan", Plural(2, "plan")
/// "2 plans".
inline std::string Plural(std::integral auto n, std::string_view singular) {
  std::string s = Plural(n, singular, singular);
  if (n != 1) s.push_back('s');
  return s;
}

}  // namespace trajlib
