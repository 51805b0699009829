// The `trajlib` commands on libraries that print what the server holds or change it: ls, show,
// add. Each returns the first error (the caller prints it as the command's one line); on
// success it has printed its result, as JSON with `as_json`.
#pragma once

#include <string>
#include <vector>

#include "idl/status.h"
#include "records.pb.h"

namespace trajlib::client {
class Client;
}  // namespace trajlib::client

namespace trajlib::cli {

/// "maze", "dog" or "unknown".
const char* RobotName(records::Robot robot);

/// `trajlib ls`: the libraries (a NOT SERVED line under each that failed to load) and, without
/// JSON, the terrains.
Status RunList(client::Client& client, bool as_json);

/// `trajlib show NAME [--trajectories]`: one library in detail; with `list_trajectories` also
/// every stored trajectory (id, origin, pairs, creation time, note) and the count per origin,
/// read with the summary at one version.
Status RunShow(client::Client& client, const std::string& name, bool list_trajectories,
               bool as_json);

/// The arguments of `trajlib add NAME FILE [--origin O] [--note TEXT]`.
struct AddArgs {
  std::string name;
  std::string file;                      ///< maze CSV or protobuf library file
  std::string origin = "demonstration";  ///< demonstration | planner | transfer | import
  std::string note;                      ///< empty: the file's notes, or its name
};

/// The trajectories `add` sends, read and checked before anything reaches the server: the file
/// (ReadLibraryFile's errors), the note (UTF-8, at most 1024 bytes) and the per-add bound
/// (65,536). Each gets the origin and note; ids and creation times are left to the store.
StatusOr<std::vector<records::Trajectory>> ReadTrajectoriesToAdd(const AddArgs& args);

/// `trajlib add`: sends `trajectories` to the library in one mutation.
Status RunAdd(client::Client& client, const AddArgs& args,
              const std::vector<records::Trajectory>& trajectories, bool as_json);

}  // namespace trajlib::cli
