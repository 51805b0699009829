// Seeded LittleDog libraries for bench-policy-query (see bench_dog_libraries.h).
#include "tests/bench/bench_dog_libraries.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/kinematics.h"
#include "drivers/dog/model.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/segmentation.h"

namespace trajlib::bench {
namespace {

constexpr int kStandRows = 30, kFlightRows = 40;
constexpr int kMaxStepsPerCrawl = 20;
constexpr double kSpeed = 0.1;  // m/s

/// A crawl of `steps` steps from (x0, y0) along `yaw` (rad from +x).
dog::Recording Crawl(double x0, double y0, double yaw, int steps) {
  constexpr std::array<dog::Leg, 4> kOrder = {dog::kHR, dog::kFR, dog::kHL, dog::kFL};
  // The trunk height at which the home pose's feet rest on z = 0.
  const double z = dog::kFootRadius - dog::FootPosition(dog::kFL, dog::HomeAngles(dog::kFL)).z();
  const Eigen::Quaterniond heading(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  dog::Recording r;
  r.terrain = "bench";
  const int rows = kStandRows + steps * (kFlightRows + kStandRows);
  for (int i = 0; i < rows; ++i) {
    dog::RecordingRow row;
    row.t = i * dog::kRecordingPeriod;
    const double s = kSpeed * row.t;
    row.trunk_position = {x0 + s * std::cos(yaw), y0 + s * std::sin(yaw), z};
    row.trunk_orientation = heading;
    row.q = dog::HomeJointAngles();
    row.contact = {true, true, true, true};
    const int in_step = i - kStandRows;
    if (in_step >= 0) {
      const int k = in_step / (kFlightRows + kStandRows);
      if (in_step % (kFlightRows + kStandRows) < kFlightRows) {
        row.contact[kOrder[static_cast<size_t>(k % 4)]] = false;
      }
    }
    r.rows.push_back(row);
  }
  return r;
}

}  // namespace

records::LibraryFile SyntheticBehaviourLibrary(const std::string& name, size_t steps,
                                               uint64_t seed) {
  records::LibraryFile file;
  records::Library* lib = file.mutable_library();
  lib->set_name(name);
  lib->set_robot(records::ROBOT_DOG);
  lib->set_kind(std::string(dog::kBehaviourKind));
  lib->set_environment_id("bench");
  lib->set_description("synthetic crawls (bench-policy-query)");
  lib->set_state_dim(12);
  lib->set_action_dim(4);
  for (int i = 0; i < 12; ++i) lib->mutable_metric()->add_weights(1);
  lib->mutable_metric()->set_group_size(3);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> x(0, 2), y(-0.5, 0.5), yaw(-M_PI, M_PI);
  size_t made = 0;
  while (made < steps) {
    const int n = static_cast<int>(std::min<size_t>(kMaxStepsPerCrawl, steps - made));
    const double x0 = x(rng), y0 = y(rng), heading = yaw(rng);
    const std::string crawl = "crawl-" + std::to_string(file.trajectories_size() + 1);
    auto cut = dog::Segment(Crawl(x0, y0, heading, n), crawl);
    if (!cut.ok()) throw std::runtime_error("segmenting " + crawl + ": " + cut.status().ToString());
    if (cut->steps.size() != static_cast<size_t>(n)) {
      throw std::runtime_error(crawl + ": " + std::to_string(cut->steps.size()) + " steps, not " +
                               std::to_string(n));
    }
    for (dog::BehaviourStep& step : cut->steps) step.terrain = "bench";
    records::Trajectory* t = file.add_trajectories();
    *t = dog::BehaviourTrajectory(cut->steps, "synthetic crawl", crawl);
    t->set_id(static_cast<uint64_t>(file.trajectories_size()));
    made += static_cast<size_t>(n);
  }
  return file;
}

records::LibraryFile StepLibraryOf(const records::LibraryFile& behaviours,
                                   const std::string& name) {
  records::LibraryFile file;
  *file.mutable_library() = behaviours.library();
  file.mutable_library()->set_name(name);
  file.mutable_library()->set_kind("step");
  file.mutable_library()->set_description("the steps of " + behaviours.library().name() +
                                          " as planner steps (bench-policy-query)");
  for (const records::Trajectory& b : behaviours.trajectories()) {
    records::Trajectory* t = file.add_trajectories();
    t->set_id(b.id());
    t->set_origin(records::ORIGIN_PLANNER);
    t->set_state_dim(12);
    t->set_action_dim(4);
    *t->mutable_states() = b.states();
    for (const records::BehaviourStep& step : b.behaviours()) {
      int leg = 0;
      while (leg < dog::kNumLegs - 1 && !step.moving(leg)) ++leg;
      t->add_actions(leg);
      for (int k = 0; k < 3; ++k) t->add_actions(step.end_feet(3 * leg + k));
    }
  }
  return file;
}

std::vector<double> DogQueryStates(const records::LibraryFile& library, std::mt19937_64& rng,
                                   size_t n) {
  std::vector<const double*> starts;
  for (const records::Trajectory& t : library.trajectories()) {
    for (int i = 0; i + 12 <= t.states_size(); i += 12) starts.push_back(t.states().data() + i);
  }
  if (starts.empty()) throw std::runtime_error(library.library().name() + " holds no steps");
  std::uniform_int_distribution<size_t> pick(0, starts.size() - 1);
  std::uniform_real_distribution<double> shift(-0.03, 0.03), foot(-0.01, 0.01), up(-0.005, 0.005);
  std::vector<double> states;
  states.reserve(12 * n);
  for (size_t q = 0; q < n; ++q) {
    const double* s = starts[pick(rng)];
    const double dx = shift(rng), dy = shift(rng);
    for (int leg = 0; leg < dog::kNumLegs; ++leg) {
      states.push_back(s[3 * leg] + dx + foot(rng));
      states.push_back(s[3 * leg + 1] + dy + foot(rng));
      states.push_back(s[3 * leg + 2] + up(rng));
    }
  }
  return states;
}

}  // namespace trajlib::bench
