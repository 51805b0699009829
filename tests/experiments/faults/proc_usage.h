// What a process of the machine holds, read from /proc: the fault experiments watch the server.
#pragma once

#include <sys/types.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace trajlib::faults {

struct ProcessUsage {
  double rss_mib = 0;  ///< VmRSS: resident now
  double hwm_mib = 0;  ///< VmHWM: the most resident at once since the process began
  uint64_t fds = 0;    ///< open file descriptors
};

/// `pid`'s usage now; zeros when it is gone.
inline ProcessUsage UsageOf(pid_t pid) {
  const std::string proc = "/proc/" + std::to_string(pid);
  ProcessUsage u;
  std::ifstream status(proc + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) u.rss_mib = std::stod(line.substr(6)) / 1024.0;
    if (line.rfind("VmHWM:", 0) == 0) u.hwm_mib = std::stod(line.substr(6)) / 1024.0;
  }
  std::error_code ec;
  for (auto it = std::filesystem::directory_iterator(proc + "/fd", ec);
       !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) {
    ++u.fds;
  }
  return u;
}

/// The middle element (the upper one of an even count); 0 when empty.
inline double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace trajlib::faults
