// What a process of the machine holds, read from /proc: the fault experiments watch the server.
#pragma once

#include <sys/types.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

namespace trajlib::faults {

struct ProcessUsage {
  double rss_mib = 0;  ///< VmRSS: resident now
  double hwm_mib = 0;  ///< VmHWM: the most resident at once since the process began
  uint64_t fds = 0;    ///< open file descriptors
  double cpu_s = 0;    ///< user + system CPU time since the process began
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
  std::ifstream stat(proc + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  // Fields after the command's closing parenthesis: state is field 3, utime 14, stime 15.
  if (const size_t close = text.rfind(')'); close != std::string::npos) {
    std::istringstream fields(text.substr(close + 2));
    std::string field;
    double ticks = 0;
    for (int k = 3; k <= 15 && fields >> field; ++k) {
      if (k >= 14) ticks += std::stod(field);
    }
    u.cpu_s = ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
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
