// exp-transfer's thesis cases for Algorithm 2 (thesis 4.5.2, figs 4.15–4.23): the gap and
// barrier source courses changed in ways that need no change of the demonstrated behaviour (the
// gap rotated, other barrier shapes) and in ways that do (the ground beyond the gap or barrier
// raised), each transferred with Algorithm 1 and Algorithm 2, searched, and the searched paths
// played in MuJoCo beside the planner alone.
#pragma once

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "idl/status.h"
#include "server/dog/transfer/library_transfer.h"
#include "server/dog/transfer/pca_basis.h"
#include "tests/experiments/dog/transfer_course.h"
#include "tests/experiments/dog/transfer_run.h"

namespace trajlib::experiments {

/// How a case changes its source course: the course's feature (the trench or the barrier: the
/// nodes along y = 0 more than 5 mm off the ground) rotated about its centre by `yaw_deg`
/// (degrees, counter-clockwise seen from above), its profile along x scaled by `scale_x` and its
/// heights by `scale_z` about the ground, then everything beyond the feature (from its far
/// edge + 1 cm to the course's end, across the whole course) raised by `raise` (m).
struct TransferCase {
  std::string name;    ///< "gap-rotated", ...
  std::string figure;  ///< the thesis's figure it stands for
  std::string source;  ///< the source course's kind: "gap" or "barrier"
  double yaw_deg = 0;
  double scale_x = 1;
  double scale_z = 1;
  double raise = 0;
  /// True when the case needs modified behaviours (the runs then also transfer with Algorithm 2
  /// without modification, to show what happens).
  bool needs_modification = false;
};

/// The thesis's cases: gap-rotated (fig 4.15: the trench turned 15°), barrier-taller (fig 4.16:
/// 1.25× as tall), barrier-thinner (0.7× as thick), barrier-angled (turned 15°), gap-raised and
/// barrier-raised (fig 4.21: the ground beyond raised 2 cm, twice the foot check's threshold and
/// within the modification's 3 cm bound).
std::vector<TransferCase> ThesisCases();

/// Where a course's feature lies along y = 0: [begin, end] in x (m). kNotFound when no node
/// there lies more than 5 mm off the ground (z = 0).
StatusOr<std::pair<double, double>> FeatureExtent(const dog::Heightmap& course);

/// The case's course made from `source` (the same grid; a point the rotation takes beyond the
/// source's edge sees its edge heights). Errors: FeatureExtent's.
StatusOr<dog::Heightmap> CaseCourse(const dog::Heightmap& source, const TransferCase& c);

struct CaseOptions {
  CourseSearchOptions course;  ///< start, the goal's y, matching and search (algorithm ignored)
  /// The goal lies this far (m) beyond the feature's far edge, at the course's y goal.
  double goal_beyond = 0.25;
  CourseRunOptions run;  ///< seeds > 0: the MuJoCo runs (start and goal from `course`)
};

/// One case: its course from `source_course`, then for Algorithm 1, Algorithm 2 (modifying) and,
/// when the case needs modification, Algorithm 2 without it: SearchOnCourse of `sources` (its
/// summary: match_count, steps_matched, most_matches, modified, fallbacks, transfer_seconds,
/// usable_steps, search) and, with run.seeds > 0, RunOnCourse of the path found (library runs;
/// the sequential planner's once, with the first). Returns {"name", "figure", "feature": [x0,
/// x1], "start", "goal", "algorithm1", "algorithm2", ["algorithm2_unmodified"], "sequential"}
/// with each algorithm's {"transfer": summary, "library_runs": tally} and one line per stage on
/// `log`. Errors: CaseCourse's, SearchOnCourse's, RunOnCourse's.
StatusOr<nlohmann::json> RunTransferCase(const TransferCase& c,
                                         const std::vector<dog::transfer::TransferSource>& sources,
                                         const dog::Heightmap& source_course,
                                         const dog::transfer::PcaBasis& basis,
                                         const CaseOptions& options, std::FILE* log);

}  // namespace trajlib::experiments
