// Benchmark of transfer algorithm 2 with behaviour modification (server/dog/transfer): crawl
// steps demonstrated on flat ground, matched onto a generated course, without modification,
// modified with the swept-volume cache, and modified without it (every modified step recomputed
// from scratch). Prints the matching time of each, the trie's and the segment cache's hit rates,
// and the speed-up of the cache. Deterministic but for the times.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <vector>

#include "drivers/dog/kinematics.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/terrain_generators.h"
#include "server/dog/transfer/algorithm2_match.h"
#include "server/dog/transfer/pca_basis.h"

namespace {

using namespace trajlib::dog;            // NOLINT
using namespace trajlib::dog::transfer;  // NOLINT
using trajlib::StatusOr;

// A crawl step on `ground` with the trunk over (x, y) heading +x: `stand` rows on four feet,
// `swing` rows with `leg` carried 6 cm forward on an arc 3 cm high, `stand` rows on four feet
// again, the trunk creeping 2 cm forward; joint angles by inverse kinematics, 100 Hz.
StatusOr<BehaviourStep> CrawlStep(const Heightmap& ground, double x, double y, Leg leg,
                                  int stand = 60, int swing = 100) {
  const double height = kFootRadius - FootPosition(kFL, HomeAngles(kFL)).z();
  Vector12d feet;
  for (Leg l : kAllLegs) {
    const Eigen::Vector2d p = Eigen::Vector2d(x, y) + FootPosition(l, HomeAngles(l)).head<2>();
    feet.segment<3>(3 * l) = Eigen::Vector3d(p.x(), p.y(), ground.Height(p) + kFootRadius);
  }
  const Eigen::Vector3d from = feet.segment<3>(3 * leg);
  const int n = 2 * stand + swing;
  BehaviourStep step;
  step.recording = "crawl";
  for (int i = 0; i < n; ++i) {
    RecordingRow row;
    row.t = 0.01 * i;
    row.trunk_position = Eigen::Vector3d(x + 0.02 * i / (n - 1), y, height);
    row.contact = {true, true, true, true};
    if (i >= stand && i < stand + swing) {
      const double s = static_cast<double>(i - stand + 1) / (swing + 1);
      feet.segment<3>(3 * leg) =
          from + Eigen::Vector3d(0.06 * s, 0, 0.03 * std::sin(std::numbers::pi * s));
      row.contact[leg] = false;
    } else if (i >= stand + swing) {
      feet.segment<3>(3 * leg) = from + Eigen::Vector3d(0.06, 0, 0);
    }
    TRAJLIB_ASSIGN_OR_RETURN(row.q, InverseKinematics(TrunkPose(row), feet));
    step.rows.push_back(row);
  }
  step.end_row = step.rows.size();
  step.start = Stance(FootCentres(step.rows.front()));
  step.end = Stance(FootCentres(step.rows.back()));
  return step;
}

struct Run {
  double seconds = 0;
  std::size_t matches = 0, modified = 0, refused = 0, proposals = 0;
  SweptVolumeCacheCounts counts;
};

Run MatchAll(Algorithm2Matcher& matcher, const std::vector<PreparedStep>& steps) {
  Run run;
  const auto t0 = std::chrono::steady_clock::now();
  for (const PreparedStep& s : steps) {
    const StepMatches m = matcher.Match(s);
    run.matches += m.matches.size();
    run.modified += m.modified_matches;
    run.refused += m.modification_refusals;
    run.proposals += m.proposals;
  }
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const PreparedStep& s : steps) {
    if (s.modifications == nullptr) continue;
    const SweptVolumeCacheCounts c = s.modifications->counts();
    run.counts.volume_hits += c.volume_hits;
    run.counts.volume_misses += c.volume_misses;
    run.counts.segment_hits += c.segment_hits;
    run.counts.segment_misses += c.segment_misses;
  }
  return run;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "bench-alg2-cache: algorithm 2 with behaviour modification, with and without the "
      "swept-volume cache"};
  std::string kind_name = "modular-rocks";
  uint64_t seed = 1;
  int boards = 1;
  int places = 3;
  bool json = false;
  app.add_option("--terrain", kind_name, "target course kind (TerrainKindName)");
  app.add_option("--seed", seed, "target course seed");
  app.add_option("--boards", boards, "target course boards");
  app.add_option("--places", places,
                 "steps per leg, demonstrated at x = 0.3, 0.4, ... on flat ground");
  app.add_flag("--json", json, "one JSON object instead of a table");
  CLI11_PARSE(app, argc, argv);

  const auto kind = ParseTerrainKind(kind_name);
  if (!kind.ok()) {
    std::fprintf(stderr, "%s\n", kind.status().ToString().c_str());
    return 2;
  }
  TerrainOptions options;
  options.boards = boards;
  const auto target = GenerateTerrain(*kind, seed, options);
  if (!target.ok()) {
    std::fprintf(stderr, "%s\n", target.status().ToString().c_str());
    return 2;
  }
  const Heightmap source(0, -0.3, 0.005, 241, 121);
  const auto basis = PcaBasis::Fit(FeaturesOnGrid(*target, 0.03), 0.95);
  if (!basis.ok()) {
    std::fprintf(stderr, "%s\n", basis.status().ToString().c_str());
    return 1;
  }
  // The steps three ways: unmodifiable, with the cache, without it.
  std::vector<PreparedStep> plain, cached, uncached;
  std::size_t rows = 0;
  const ModificationParams modification;
  for (int p = 0; p < places; ++p) {
    for (Leg leg : kAllLegs) {
      const auto step = CrawlStep(source, 0.3 + 0.1 * p, 0, leg);
      if (!step.ok()) {
        std::fprintf(stderr, "%s\n", step.status().ToString().c_str());
        return 1;
      }
      const auto with = PrepareBehaviourStep(source, *step, {}, modification);
      if (!with.ok()) {
        std::fprintf(stderr, "%s\n", with.status().ToString().c_str());
        return 1;
      }
      rows = step->rows.size();
      cached.push_back(*with);
      PreparedStep without = *with;
      without.modifications =
          std::move(SweptVolumeCache::Create(*step, with->source.frame, source, with->feet,
                                             modification, {}, /*cache=*/false)
                        .value());
      uncached.push_back(without);
      PreparedStep none = *with;
      none.modifications = nullptr;
      plain.push_back(none);
    }
  }
  Algorithm2Params params;
  params.components = std::min(8, basis->components());
  auto matcher = Algorithm2Matcher::Create(*target, *basis, params);
  params.modify = true;
  auto modifying = Algorithm2Matcher::Create(*target, *basis, params);
  if (!matcher.ok() || !modifying.ok()) {
    std::fprintf(stderr, "%s\n", (matcher.ok() ? modifying : matcher).status().ToString().c_str());
    return 1;
  }
  matcher->Prepare({0.0}, 2);
  modifying->Prepare({0.0}, 2);
  const Run a = MatchAll(*matcher, plain);
  const Run b = MatchAll(*modifying, cached);
  const Run c = MatchAll(*modifying, uncached);
  auto rate = [](std::size_t hits, std::size_t misses) {
    return hits + misses == 0 ? 0.0
                              : static_cast<double>(hits) / static_cast<double>(hits + misses);
  };
  nlohmann::json out = {
      {"terrain", kind_name},
      {"seed", seed},
      {"boards", boards},
      {"steps", plain.size()},
      {"rows_per_step", rows},
      {"proposals", a.proposals},
      {"unmodified", {{"seconds", a.seconds}, {"matches", a.matches}}},
      {"cached",
       {{"seconds", b.seconds},
        {"matches", b.matches},
        {"modified", b.modified},
        {"refused", b.refused},
        {"volume_hits", b.counts.volume_hits},
        {"volume_misses", b.counts.volume_misses},
        {"segment_hits", b.counts.segment_hits},
        {"segment_misses", b.counts.segment_misses}}},
      {"uncached",
       {{"seconds", c.seconds}, {"matches", c.matches}, {"volumes", c.counts.volume_misses}}},
  };
  if (json) {
    std::printf("%s\n", out.dump(2).c_str());
    return 0;
  }
  std::printf(
      "%s, seed %llu, %d board(s); %zu crawl steps of %zu rows from flat ground; "
      "%zu proposals\n",
      kind_name.c_str(), static_cast<unsigned long long>(seed), boards, plain.size(), rows,
      a.proposals);
  std::printf("%-28s %9s %8s %9s %8s\n", "run", "seconds", "matches", "modified", "refused");
  std::printf("%-28s %9.3f %8zu %9s %8s\n", "unmodified", a.seconds, a.matches, "-", "-");
  std::printf("%-28s %9.3f %8zu %9zu %8zu\n", "modified, cache", b.seconds, b.matches, b.modified,
              b.refused);
  std::printf("%-28s %9.3f %8zu %9zu %8zu\n", "modified, no cache", c.seconds, c.matches,
              c.modified, c.refused);
  std::printf(
      "trie: %zu hits, %zu misses (hit rate %.1f %%); segments: %zu hits, %zu misses "
      "(%.1f %%)\n",
      b.counts.volume_hits, b.counts.volume_misses,
      100 * rate(b.counts.volume_hits, b.counts.volume_misses), b.counts.segment_hits,
      b.counts.segment_misses, 100 * rate(b.counts.segment_hits, b.counts.segment_misses));
  std::printf("cache speed-up over no cache: %.2fx; modified / unmodified time: %.2fx\n",
              b.seconds > 0 ? c.seconds / b.seconds : 0.0,
              a.seconds > 0 ? b.seconds / a.seconds : 0.0);
  return 0;
}
