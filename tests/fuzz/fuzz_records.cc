// FuzzRecords: protobuf records as the store and the wire decode them, and the checks after.
#include <string>
#include <string_view>

#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/terrain_record.h"
#include "drivers/maze/layout.h"
#include "records.pb.h"
#include "storage/store.h"
#include "tests/fuzz/fuzz_entries.h"

namespace trajlib::fuzz {
namespace {

// The checks an imported library file passes on the server: the library record, each
// trajectory against its dimensions, a maze library's layout, a behaviour library's steps.
void CheckLibraryFile(const records::LibraryFile& file) {
  const records::Library& lib = file.library();
  if (!storage::ValidateLibrary(lib).ok()) return;
  if (lib.robot() == records::ROBOT_MAZE && !lib.environment().empty()) {
    (void)maze::ParseLayout(lib.environment(), "environment");
  }
  for (const records::Trajectory& t : file.trajectories()) {
    if (!storage::ValidateTrajectory(t, lib.state_dim(), lib.action_dim()).ok()) continue;
    if (t.behaviours_size() > 0) (void)dog::TrajectoryBehaviours(t);
  }
}

void CheckTrajectory(const records::Trajectory& t) {
  if (!storage::ValidateTrajectory(t, t.state_dim(), t.action_dim()).ok()) return;
  if (t.behaviours_size() > 0) (void)dog::TrajectoryBehaviours(t);
}

// Parses `bytes` as M and, when it parses, runs `check` on it and serialises it again.
template <typename M, typename Check>
void Decode(std::string_view bytes, Check check) {
  M m;
  if (!m.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) return;
  check(m);
  (void)m.SerializeAsString();
}

constexpr auto kNoCheck = [](const auto&) {};

}  // namespace

int FuzzRecords(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  switch (data[0] % 16) {
    case 0:  // a library import, a store's library row and trajectories
      Decode<records::LibraryFile>(bytes, CheckLibraryFile);
      break;
    case 1:  // a stored trajectory
      Decode<records::Trajectory>(bytes, CheckTrajectory);
      break;
    case 2:  // AddTrajectoriesRequest.trajectories
      Decode<records::TrajectoryList>(bytes, [](const records::TrajectoryList& l) {
        for (const records::Trajectory& t : l.trajectories()) CheckTrajectory(t);
      });
      break;
    case 3:  // a terrain import, a stored terrain
      Decode<records::Terrain>(bytes, [](const records::Terrain& t) {
        if (storage::ValidateTerrain(t).ok()) (void)dog::TerrainFromRecord(t);
      });
      break;
    case 4:  // a demonstration (LibraryAddDemonstration's payload)
      Decode<records::Recording>(
          bytes, [](const records::Recording& r) { (void)dog::RecordingFromRecord(r); });
      break;
    case 5:  // a demonstrated step
      Decode<records::BehaviourStep>(
          bytes, [](const records::BehaviourStep& s) { (void)dog::BehaviourStepFromRecord(s); });
      break;
    case 6:  // a stored transfer basis
      Decode<records::TransferBasis>(
          bytes, [](const records::TransferBasis& b) { (void)storage::ValidateTransferBasis(b); });
      break;
    case 7:
      Decode<records::Library>(
          bytes, [](const records::Library& l) { (void)storage::ValidateLibrary(l); });
      break;
    // Replies the clients decode.
    case 8:
      Decode<records::LibraryList>(bytes, kNoCheck);
      break;
    case 9:
      Decode<records::LibrarySummary>(bytes, kNoCheck);
      break;
    case 10:
      Decode<records::TrajectoryCatalog>(bytes, kNoCheck);
      break;
    case 11:
      Decode<records::TerrainList>(bytes, kNoCheck);
      break;
    case 12:
      Decode<records::MutationAnswer>(bytes, kNoCheck);  // the store's request journal
      break;
    case 13:
      Decode<records::TransferReport>(bytes, kNoCheck);
      break;
    case 14:
      Decode<records::SearchReport>(bytes, kNoCheck);
      break;
    default:
      Decode<records::VerifyReport>(bytes, kNoCheck);
      break;
  }
  return 0;
}

}  // namespace trajlib::fuzz
