// FuzzJsonFiles: the JSON files the command lines read from their users, the first byte choosing
// the format: a joystick script (`trajlib-dog demo --script`), a dog run trace (`trajlib render
// --run`), maze trial traces (`trajlib render --trace`), value-function transfer results
// (`trajlib render --transfer-results`) and a footsteps file (`trajlib-dog walk --steps`). Each
// format with a writer is written back when it parses, and must parse again to what writes the
// same text. A script that parses and lasts at most a minute is then bound to the dog standing on
// flat ground (DemoPlayer::Create, as `trajlib-dog demo` checks it) and, when accepted, played
// with the robot following exactly. Footsteps that parse are checked for reach from the dog
// standing on the same ground, as `trajlib-dog walk` checks them.
#include <string>
#include <string_view>
#include <vector>

#include "clients/cli/transfer_plot.h"
#include "drivers/dog/heightmap.h"
#include "drivers/dog/io/run_trace.h"
#include "drivers/dog/kinematics.h"
#include "drivers/dog/model.h"
#include "drivers/dog/sim/demo_player.h"
#include "drivers/dog/sim/demo_script.h"
#include "drivers/dog/sim/footsteps_file.h"
#include "drivers/maze/trace.h"
#include "tests/fuzz/fuzz_entries.h"
#include "tests/fuzz/fuzz_require.h"

namespace trajlib::fuzz {
namespace {

// Parse, write, parse again, write again: the second parse succeeds and both writes agree.
// Returns the first parse.
template <typename Parse, typename Write>
auto RoundTrip(std::string_view text, Parse parse, Write write, const char* format) {
  auto first = parse(text);
  if (!first.ok()) return first;
  const std::string written = write(*first);
  auto second = parse(written);
  Require(second.ok(), format, second.status());
  Require(write(*second) == written, format, Status::Internal("reads back to another document"));
  return first;
}

// Scripts longer than this are only parsed: the player checks reachability every 10 ms of a
// script, so an input's time would be its script's length (up to an hour per command).
constexpr double kMaxPlayedS = 60;

// A parsed script bound to the dog standing in its home pose at the script's start (the origin
// when it has none) on flat ground from -1 to 3 m in x and -1 to 1 m in y, and played with the
// measured state always the commanded one.
const dog::Heightmap& FlatGround() {
  static const dog::Heightmap* const flat = new dog::Heightmap(-1, -1, 0.01, 401, 201, 0.0);
  return *flat;
}

void Play(const dog::sim::DemoScript& script) {
  double length = 0;
  for (const dog::sim::DemoCommand& c : script.commands) length += c.duration;
  if (!(length <= kMaxPlayedS)) return;
  const dog::Heightmap* const flat = &FlatGround();
  const dog::sim::DemoStart start = script.start.value_or(dog::sim::DemoStart{});
  Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
  trunk.linear() = Eigen::AngleAxisd(start.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  trunk.translation() = Eigen::Vector3d(start.x, start.y, dog::kHomeTrunkHeight - 0.0003);
  const dog::Vector12d feet = dog::FootPositions(trunk, dog::HomeJointAngles());
  StatusOr<dog::sim::DemoPlayer> player = dog::sim::DemoPlayer::Create(script, *flat, trunk, feet);
  if (!player.ok()) return;
  dog::Vector12d q = player->joint_targets();
  while (!player->done()) q = player->Update(player->desired().trunk, q, 0.01);
}

// Footsteps on the flat ground, checked for reach from the dog standing at the origin.
void Footsteps(std::string_view text) {
  const dog::Heightmap& flat = FlatGround();
  const StatusOr<std::vector<dog::sim::Footstep>> steps =
      dog::sim::ParseFootsteps(text, "fuzz.json", flat);
  if (!steps.ok()) return;
  Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
  trunk.translation() = Eigen::Vector3d(0, 0, dog::kHomeTrunkHeight);
  const dog::Vector12d feet = dog::FootPositions(trunk, dog::HomeJointAngles());
  (void)dog::sim::CheckFootstepsReachable("fuzz.json", flat, feet, *steps);
}

}  // namespace

int FuzzJsonFiles(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
  // Bytes 0..247 pick the formats as before footsteps files joined (the corpus keeps its
  // meaning), 248..255 a footsteps file.
  if (data[0] >= 248) {
    Footsteps(text);
    return 0;
  }
  switch (data[0] % 4) {
    case 0: {
      const StatusOr<dog::sim::DemoScript> script = RoundTrip(
          text, [](std::string_view t) { return dog::sim::ParseDemoScript(t); },
          [](const dog::sim::DemoScript& s) { return dog::sim::DemoScriptToJson(s); },
          "a joystick script written by DemoScriptToJson");
      if (script.ok()) Play(*script);
      break;
    }
    case 1:
      (void)RoundTrip(
          text, [](std::string_view t) { return dog::ParseDogRunTrace(t, "fuzz.json"); },
          [](const dog::DogRunTrace& t) { return dog::DogRunTraceToJson(t); },
          "a dog run trace written by DogRunTraceToJson");
      break;
    case 2:
      (void)RoundTrip(
          text, [](std::string_view t) { return maze::ParseTraces(t, "fuzz.json"); },
          [](const std::vector<maze::TrialTrace>& t) { return maze::TracesToJson(t); },
          "maze trial traces written by TracesToJson");
      break;
    default:
      // No writer: the results are exp-dp-transfer's. Both readings of the document.
      for (bool per_sequence : {false, true}) {
        (void)cli::TransferCurvesFromJson(std::string(text), "fuzz.json", per_sequence);
      }
      break;
  }
  return 0;
}

}  // namespace trajlib::fuzz
