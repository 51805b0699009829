// Test support: maze library records the tests create on a server.
#pragma once

#include <fstream>
#include <iterator>
#include <string>

#include "records.pb.h"
#include "tests/support/dds_env.h"

namespace trajlib::testing {

/// A maze library record named `name` with the layout of the 8-hole BRIO board
/// (drivers/maze/data/brio-8-holes.json of the source tree): a library the server can grow.
inline records::Library Brio8HolesLibrary(const std::string& name) {
  std::ifstream f(SourceDir() + "/drivers/maze/data/brio-8-holes.json");
  records::Library lib;
  lib.set_name(name);
  lib.set_robot(records::ROBOT_MAZE);
  lib.set_environment(std::string((std::istreambuf_iterator<char>(f)), {}));
  return lib;
}

}  // namespace trajlib::testing
