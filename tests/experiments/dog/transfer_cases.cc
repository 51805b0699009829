// exp-transfer's thesis cases for Algorithm 2 (see transfer_cases.h).
#include "tests/experiments/dog/transfer_cases.h"

#include <cmath>
#include <numbers>
#include <utility>

namespace trajlib::experiments {
namespace {

using json = nlohmann::json;

constexpr double kFeatureHeight = 0.005;  // m: a node this far off the ground is the feature's

// What the summary of a SearchOnCourse keeps (the matches themselves are many).
json Summary(const json& course) {
  json s;
  for (const char* k :
       {"algorithm", "match_count", "steps_matched", "most_matches", "modified", "fallbacks",
        "chained", "source_steps", "transfer_seconds", "usable_steps", "search"}) {
    if (course.contains(k)) s[k] = course[k];
  }
  return s;
}

}  // namespace

std::vector<TransferCase> ThesisCases() {
  return {
      {"gap-rotated", "4.15, 4.17, 4.19", "gap", 15, 1, 1, 0, false},
      {"barrier-taller", "4.16, 4.18, 4.20", "barrier", 0, 1, 1.25, 0, false},
      {"barrier-thinner", "4.16, 4.18, 4.20", "barrier", 0, 0.7, 1, 0, false},
      {"barrier-angled", "4.16, 4.18, 4.20", "barrier", 15, 1, 1, 0, false},
      {"gap-raised", "4.21a, 4.22", "gap", 0, 1, 1, 0.02, true},
      {"barrier-raised", "4.21b, 4.23", "barrier", 0, 1, 1, 0.02, true},
  };
}

StatusOr<std::pair<double, double>> FeatureExtent(const dog::Heightmap& course) {
  double begin = INFINITY, end = -INFINITY;
  for (int ix = 0; ix < course.nx(); ++ix) {
    const double x = course.x0() + ix * course.resolution();
    if (std::abs(course.Height(x, 0.0)) > kFeatureHeight) {
      begin = std::min(begin, x);
      end = std::max(end, x);
    }
  }
  if (!std::isfinite(begin)) {
    return Status::NotFound("the course has no gap or barrier along y = 0");
  }
  return std::make_pair(begin, end);
}

StatusOr<dog::Heightmap> CaseCourse(const dog::Heightmap& source, const TransferCase& c) {
  TRAJLIB_ASSIGN_OR_RETURN(const auto extent, FeatureExtent(source));
  const double cx = 0.5 * (extent.first + extent.second);
  const double yaw = -c.yaw_deg * std::numbers::pi / 180;  // back into the source
  const double cos_yaw = std::cos(yaw), sin_yaw = std::sin(yaw);
  dog::Heightmap out = source;
  for (int iy = 0; iy < out.ny(); ++iy) {
    for (int ix = 0; ix < out.nx(); ++ix) {
      const double px = out.x0() + ix * out.resolution();
      const double py = out.y0() + iy * out.resolution();
      const double qx = (cos_yaw * (px - cx) - sin_yaw * py) / c.scale_x;
      const double qy = sin_yaw * (px - cx) + cos_yaw * py;
      double z = c.scale_z * source.Height(cx + qx, qy);
      if (c.raise != 0 && px >= extent.second + 0.01) z += c.raise;
      out.at(ix, iy) = z;
    }
  }
  return out;
}

StatusOr<json> RunTransferCase(const TransferCase& c,
                               const std::vector<dog::transfer::TransferSource>& sources,
                               const dog::Heightmap& source_course,
                               const dog::transfer::PcaBasis& basis, const CaseOptions& options,
                               std::FILE* log) {
  TRAJLIB_ASSIGN_OR_RETURN(const dog::Heightmap course, CaseCourse(source_course, c));
  TRAJLIB_ASSIGN_OR_RETURN(const auto extent, FeatureExtent(source_course));
  CourseSearchOptions search = options.course;
  // The feature's far edge: as far as the scaled (and rotated) feature reaches along y = 0.
  const double half = 0.5 * (extent.second - extent.first) * c.scale_x;
  const double centre = 0.5 * (extent.first + extent.second);
  // Turned by the yaw, the feature is 1 / cos(yaw) as wide along y = 0.
  const double reach = half / std::cos(c.yaw_deg * std::numbers::pi / 180);
  search.goal_x = centre + reach + options.goal_beyond;
  json out{{"name", c.name},
           {"figure", c.figure},
           {"source", c.source},
           {"yaw_deg", c.yaw_deg},
           {"scale_x", c.scale_x},
           {"scale_z", c.scale_z},
           {"raise_m", c.raise},
           {"feature", {centre - reach, centre + reach}},
           {"start", {search.start_x, search.start_y, search.start_yaw}},
           {"goal", {search.goal_x, search.goal_y}}};
  struct Variant {
    const char* key;
    int algorithm;
    bool modify;
  };
  std::vector<Variant> variants = {{"algorithm1", 1, false}, {"algorithm2", 2, true}};
  if (c.needs_modification) variants.push_back({"algorithm2_unmodified", 2, false});
  bool sequential_done = false;
  for (const Variant& v : variants) {
    search.algorithm = v.algorithm;
    search.algorithm2.modify = v.modify;
    std::vector<records::Trajectory> path;
    TRAJLIB_ASSIGN_OR_RETURN(const json r, SearchOnCourse(sources, course, basis, search, &path));
    json entry{{"transfer", Summary(r)}};
    std::fprintf(log,
                 "%s %s: %d matches of %d steps (most %d of one, %d modified), path %s "
                 "(%d demonstrated, %d planned), %.1f s\n",
                 c.name.c_str(), v.key, r["match_count"].get<int>(), r["source_steps"].get<int>(),
                 r["most_matches"].get<int>(), r["modified"].get<int>(),
                 r["search"]["found"].get<bool>() ? "found" : "not found",
                 r["search"]["demonstrated"].get<int>(), r["search"]["planned"].get<int>(),
                 r["transfer_seconds"].get<double>() + r["search"]["seconds"].get<double>());
    if (options.run.seeds > 0 && (!path.empty() || !sequential_done)) {
      CourseRunOptions run = options.run;
      run.start_x = search.start_x;
      run.start_y = search.start_y;
      run.start_yaw = search.start_yaw;
      run.goal_x = search.goal_x;
      run.goal_y = search.goal_y;
      run.sequential = run.sequential && !sequential_done;
      TRAJLIB_ASSIGN_OR_RETURN(const json runs, RunOnCourse(course, path, run));
      if (!path.empty() && runs.contains("library")) {
        json tally = runs["library"];
        tally.erase("runs");
        entry["library_runs"] = tally;
      }
      if (runs.contains("sequential")) {
        json tally = runs["sequential"];
        tally.erase("runs");
        out["sequential"] = tally;
        sequential_done = true;
      }
    }
    out[v.key] = entry;
  }
  return out;
}

}  // namespace trajlib::experiments
