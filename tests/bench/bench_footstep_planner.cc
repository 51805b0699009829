// Benchmark of the footstep planner (server/dog): planning time and steps across one board of
// each generated terrain, from the course start, over seeded terrains. Prints its seeds.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "drivers/dog/terrain_generators.h"
#include "server/dog/footstep_planner.h"

namespace {

using trajlib::dog::FootstepPlanner;
using trajlib::dog::TerrainKind;

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

trajlib::dog::Stance HomeStance(const trajlib::dog::Heightmap& t, const Eigen::Vector2d& xy) {
  trajlib::dog::Stance s;
  for (trajlib::dog::Leg leg : trajlib::dog::kAllLegs) {
    const Eigen::Vector2d p = xy + trajlib::dog::NominalFoot(leg).head<2>();
    s.set_foot(leg, {p.x(), p.y(), t.Height(p.x(), p.y()) + trajlib::dog::kFootRadius});
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench-footstep-planner: footstep plans across one generated board"};
  int seeds = 5;
  uint64_t first_seed = 1;
  double budget = 1.0;
  double distance = 0.6;
  uint64_t max_expansions = 0;
  bool json = false;
  bool verbose = false;
  app.add_option("--seeds", seeds, "terrains per kind (seeds first_seed, first_seed + 1, ...)");
  app.add_option("--first-seed", first_seed, "first terrain seed");
  app.add_option("--time", budget, "planning budget per request (s)");
  app.add_option("--distance", distance, "goal distance ahead of the course start (m)");
  app.add_option("--max-expansions", max_expansions,
                 "budget in expansions instead of time (deterministic; --time still caps it)");
  app.add_flag("--verbose", verbose,
               "every plan's improvements (expansions, s, cost, eps, steps) on stderr");
  app.add_flag("--json", json, "one JSON object instead of a table");
  CLI11_PARSE(app, argc, argv);

  const std::vector<TerrainKind> kinds = {
      TerrainKind::kFlat,   TerrainKind::kModularRocks, TerrainKind::kTruncatedRocks,
      TerrainKind::kSlopes, TerrainKind::kGap,          TerrainKind::kBarrier};
  nlohmann::json out = {{"seeds", seeds},
                        {"first_seed", first_seed},
                        {"time_s", budget},
                        {"distance_m", distance},
                        {"terrains", nlohmann::json::array()}};
  if (!json) {
    std::printf("seeds %llu..%llu, budget %.2f s, goal %.2f m ahead\n",
                static_cast<unsigned long long>(first_seed),
                static_cast<unsigned long long>(first_seed + seeds - 1), budget, distance);
    std::printf("%-16s %6s %14s %12s %12s %11s %8s %14s %9s %12s\n", "terrain", "exact",
                "first plan s", "first steps", "final steps", "search eps", "bound", "expansions/s",
                "build s", "new slope s");
  }
  for (TerrainKind kind : kinds) {
    std::vector<double> first_s, first_steps, final_steps, final_eps, search_eps, final_cost, rate;
    std::vector<double> build_s, slope_s;
    int exact = 0;
    for (int k = 0; k < seeds; ++k) {
      const uint64_t seed = first_seed + static_cast<uint64_t>(k);
      const auto terrain = trajlib::dog::GenerateTerrain(kind, seed);
      if (!terrain.ok()) {
        std::fprintf(stderr, "%s\n", terrain.status().ToString().c_str());
        return 1;
      }
      const auto built = std::chrono::steady_clock::now();
      const auto planner = FootstepPlanner::Create(*terrain);
      if (!planner.ok()) {
        std::fprintf(stderr, "%s\n", planner.status().ToString().c_str());
        return 1;
      }
      // A planner for another slope limit from this one (what the server does when a request
      // names a new limit on a terrain it has a planner of): the terrain and features shared.
      const auto derived = std::chrono::steady_clock::now();
      trajlib::dog::FootstepPlannerParams other;
      other.foothold.max_slope = 0.35;
      const auto sibling = (*planner)->WithParams(other);
      const auto end = std::chrono::steady_clock::now();
      if (!sibling.ok()) {
        std::fprintf(stderr, "%s\n", sibling.status().ToString().c_str());
        return 1;
      }
      build_s.push_back(std::chrono::duration<double>(derived - built).count());
      slope_s.push_back(std::chrono::duration<double>(end - derived).count());
      const Eigen::Vector2d start = trajlib::dog::CourseStart();
      trajlib::dog::FootstepRequest request;
      request.start = HomeStance(*terrain, start);
      request.goal.center = start + Eigen::Vector2d(distance, 0.0);
      request.first_leg = trajlib::dog::kFL;
      trajlib::dog::FootstepPlannerLimits limits;
      limits.time = std::chrono::duration<double>(budget);
      if (max_expansions > 0) limits.max_expansions = max_expansions;
      const trajlib::dog::FootstepPlan plan = (*planner)->Plan(request, limits);
      if (verbose) {
        std::fprintf(stderr, "%s seed %llu: %s, %llu expansions in %.3f s\n",
                     std::string(trajlib::dog::TerrainKindName(kind)).c_str(),
                     static_cast<unsigned long long>(seed), plan.message.c_str(),
                     static_cast<unsigned long long>(plan.expansions), plan.seconds);
        for (const auto& i : plan.improvements) {
          std::fprintf(stderr, "  %8llu %7.3f s  cost %7.2f  eps %.2f  %d steps\n",
                       static_cast<unsigned long long>(i.expansions), i.seconds, i.cost, i.epsilon,
                       i.steps);
        }
      }
      if (plan.seconds > 0) rate.push_back(static_cast<double>(plan.expansions) / plan.seconds);
      if (plan.status != trajlib::dog::PlannerStatus::kExactSolution) continue;
      ++exact;
      first_s.push_back(plan.improvements.front().seconds);
      first_steps.push_back(plan.improvements.front().steps);
      final_steps.push_back(static_cast<double>(plan.steps.size()));
      final_eps.push_back(plan.epsilon);
      search_eps.push_back(plan.improvements.back().epsilon);
      final_cost.push_back(plan.cost);
    }
    const std::string name(trajlib::dog::TerrainKindName(kind));
    out["terrains"].push_back({{"terrain", name},
                               {"exact", exact},
                               {"median_first_plan_s", Median(first_s)},
                               {"median_first_steps", Median(first_steps)},
                               {"median_final_steps", Median(final_steps)},
                               {"median_final_epsilon", Median(final_eps)},
                               {"median_search_epsilon", Median(search_eps)},
                               {"median_final_cost", Median(final_cost)},
                               {"median_expansions_per_s", Median(rate)},
                               {"median_build_s", Median(build_s)},
                               {"median_other_slope_s", Median(slope_s)}});
    if (!json) {
      std::printf("%-16s %3d/%-2d %14.4f %12.1f %12.1f %11.2f %8.2f %14.0f %9.4f %12.5f\n",
                  name.c_str(), exact, seeds, Median(first_s), Median(first_steps),
                  Median(final_steps), Median(search_eps), Median(final_eps), Median(rate),
                  Median(build_s), Median(slope_s));
    }
  }
  if (json) std::printf("%s\n", out.dump().c_str());
  return 0;
}
