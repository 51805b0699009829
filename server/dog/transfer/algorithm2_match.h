// Algorithm 2's matching of one step (thesis 4.5.1, Algorithm 2): a lower-dimensional PCA only
// proposes places; around each proposal a local search over positions and yaws takes the pose of
// least foot error, which must pass the foot check and the clearance check of the step's swept
// volume; when the foot errors there barely vary, the search is redone by clearance alone; every
// accepted match excludes a neighbourhood from further matches of the step.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <memory>
#include <optional>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/segmentation.h"
#include "drivers/dog/stance.h"
#include "idl/status.h"
#include "server/dog/transfer/behaviour_modification.h"
#include "server/dog/transfer/feature_match.h"
#include "server/dog/transfer/foot_check.h"
#include "server/dog/transfer/pca_basis.h"
#include "server/dog/transfer/swept_volume.h"
#include "server/dog/transfer/swept_volume_cache.h"

namespace trajlib::dog::transfer {

/// Algorithm 2's parameters. Where the thesis gives no value, the default is chosen here
/// (server/dog/transfer/README.md says which need measuring).
struct Algorithm2Params {
  /// The target's sampling (position_step, yaw_step, yaw_range; as Algorithm 1's). Its
  /// `components` and `max_error` are replaced by the two fields below; `refine` is not used;
  /// `tie_error` orders the proposals (TargetFeatures::Candidates: within a tier, nearest to
  /// the step's own pose first).
  MatchParams sampling;
  /// PCA components the proposals compare (>= 1; at most the basis's): fewer than Algorithm 1's,
  /// since PCA only proposes.
  int components = 8;
  /// Proposals are taken in ascending squared PCA error (m²) until it exceeds this cut-off:
  /// 464 · (20 mm)², five times Algorithm 1's RMS threshold. The proposals are the coarse
  /// grid's poses, which near sharp edges lie far from a window's own error: on the shipped
  /// gap demonstration's own course the grid pose nearest to a step's own place errs by up to
  /// 21 mm RMS (README.md).
  double max_pca_error = 464 * 0.020 * 0.020;
  /// The local search around a proposal: positions within ±search_radius (m) in x and y in
  /// steps of search_step (m, > 0), yaws within ±search_yaw (rad) in steps of search_yaw_step
  /// (rad, > 0); by default ±2 cm at 5 mm (one grid step at a quarter of it) and ±5° at 2.5°
  /// (one heading step at half of it): 405 poses.
  double search_radius = 0.02;
  double search_step = 0.005;
  double search_yaw = 0.08726646259971647;       ///< 5°
  double search_yaw_step = 0.04363323129985824;  ///< 2.5°
  /// Of local-search poses whose foot errors tie, the one whose whole feature (the target's
  /// heights around it, mean-subtracted) lies nearest the source step's, when the two differ by
  /// more than feature_tie (m², squared error over the 464 samples); then, of those still tied,
  /// the one nearest the step's recorded pose. Without it (the default), only the latter: where
  /// the feet find flat ground across the local search (a trench's two sides), the recorded
  /// heading wins, not the one that lines the step up with what it crosses. Measured on the
  /// rotated gap (server/dog/transfer/README.md): the chains then turn with the trench, but the
  /// path found crossed in MuJoCo on 0 of 10 seeds against 4 of 10 without it.
  bool tie_by_feature = false;
  double feature_tie = 464 * 0.0005 * 0.0005;
  /// The foot check fails when any foot point's height over the terrain changes by more than
  /// this (m) after the best vertical offset (FootEvaluation). 1 cm: about the foot radius.
  double max_foot_change = 0.01;
  /// The clearance check fails when a cell comes below min(its source clearance, 0) by more than
  /// this (m, SweptVolume::Margin). 1 cm, as the foot check: a stance foot that passes that
  /// check may sink by up to as much.
  double clearance_tolerance = 0.01;
  /// The variance fallback: when the foot errors (m) over the local search's poses have a
  /// standard deviation below this (m; variance below its square), the foot check told nothing
  /// and a failed clearance check is followed by a search by clearance alone; otherwise a
  /// failed check is final. 2 mm.
  double informative_spread = 0.002;
  /// After a match, proposals and local-search poses whose origin lies within this (m,
  /// horizontally, any yaw) of it are excluded: about half a body length.
  double exclusion_radius = 0.15;
  /// Matches of one step at most (0: no limit); Algorithm2Matcher::Match's, not the chained
  /// ones TransferLibraries adds after it (`chain`), which neither this nor exclusion_radius
  /// limits.
  std::size_t max_matches = 0;
  /// Behaviour modification (thesis 4.5.1): when the pose of least foot error fails the foot
  /// check and a step has a modification cache (PrepareBehaviourStep with modification
  /// parameters, whose bound and resolution apply), the stance deltas ChooseDeltas picks there
  /// are tried if they would make the foot check pass; the modified step (SweptVolumeCache::Get)
  /// is then checked like any other: the foot check on its foot points (a failure is final),
  /// the clearance check on its volume (a failure goes to the variance fallback, which then
  /// also weighs, at every pose that fails the foot check, the modified step its deltas
  /// explain). Off by default.
  bool modify = false;
  /// Chained placement (not in the thesis; TransferLibraries): a demonstrated step's first
  /// match, and every match chained from one, proposes its recorded neighbours (the steps
  /// before and after it in the same recording) at the place the same rigid motion takes them,
  /// so that where a match was found the recording's next and previous steps follow on from it
  /// exactly, as recorded. Each such pose is checked as it is (Algorithm2Matcher::Chain: the
  /// foot and clearance checks, and modification, of a local search of that one pose). Matches
  /// placed one step at a time do not follow on where a feature fits along a line (a trench or wall
  /// turned on the target fits anywhere along it): without this, the search can only join them with
  /// planner steps, which cannot cross what the demonstration crosses.
  bool chain = true;
  /// A neighbour's match whose frame lies within chain_follow (m, horizontally) and
  /// chain_follow_yaw (rad) of the chained pose already follows on (the search joins it): no
  /// chained match is added there. 1 cm and 2.5°: each foot then lies within about 1.7 cm of
  /// the chained place. Both > 0: a chained match's own neighbour back towards where it came
  /// from lands on that match again (to rounding), and must count as following on.
  double chain_follow = 0.01;
  double chain_follow_yaw = 0.04363323129985824;
  /// Where the chained pose itself fails the checks, a local search around it within
  /// ±chain_search_radius (m, at search_step) and ±chain_search_yaw (rad, at search_yaw_step),
  /// so that a match's own pose error (up to half a local-search step) growing along a chain
  /// does not end it. 0 and 0 (the default): the pose alone. 1 cm and 2.5° were measured worse
  /// on the rotated gap (server/dog/transfer/README.md): more chains reach across the course,
  /// and the path found began with a step recorded beyond the trench.
  double chain_search_radius = 0;
  double chain_search_yaw = 0;
};

/// What Algorithm 2 precomputes for a source step: its feature (proposals), its foot points
/// (foot check) and its swept volume (clearance check; none for a planner step, whose trunk and
/// swing the controller makes at run time, so that the clearance check passes).
struct PreparedStep {
  SourceStep source;
  std::vector<FootPoint> feet;
  std::optional<SweptVolume> volume;
  /// A demonstrated step's modified versions (null: the step cannot be modified: a planner
  /// step, or prepared without modification parameters). Shared by copies; thread-safe.
  std::shared_ptr<SweptVolumeCache> modifications;
};

/// A demonstrated step on its terrain `source`: MakeSourceStep at its start,
/// BehaviourFootPoints and SweptVolume::OfBehaviour in its frame; with `modification`, also its
/// SweptVolumeCache (nothing modified until a match asks). Their errors.
StatusOr<PreparedStep> PrepareBehaviourStep(
    const Heightmap& source, const BehaviourStep& step, const SweptVolumeParams& volume = {},
    const std::optional<ModificationParams>& modification = std::nullopt);
/// A planner step from `start` on `source`: MakeSourceStep, PlannerStepFootPoints, no volume.
StatusOr<PreparedStep> PreparePlannerStep(const Heightmap& source, const Stance& start,
                                          const Step& step);

/// One accepted placement.
struct CheckedMatch {
  /// The frame (origin z: the step's own height moved by the foot check's offset), the
  /// proposal's squared PCA error (m²) and the motion that moves the step's states there.
  Match match;
  FootEvaluation feet;  ///< the foot check at the frame
  /// SweptVolume::Margin at the frame (m; +infinity for a step without volume).
  double clearance_margin = 0;
  /// True when the variance fallback chose it (by clearance alone).
  bool by_clearance = false;
  /// True when a recorded neighbour's match proposed it (Algorithm2Params::chain); `match.error`
  /// is then that match's.
  bool chained = false;
  /// True when the step is matched modified (Algorithm2Params::modify): `feet` and
  /// `clearance_margin` are then the modified step's, and `deltas` says how.
  bool modified = false;
  /// Per stance of the step (SweptVolumeCache::stances(), StepStances order), how far it moves
  /// up (+) or down (m, multiples of delta_step): ModifyRows with these makes the modified
  /// joint angles. Empty unless modified.
  std::vector<double> deltas;
};

/// The local search around one proposal.
struct LocalSearch {
  enum class Outcome {
    kMatched,  ///< the pose of least foot error passed both checks (or the fallback's)
    /// the pose of least foot error failed the foot check (modified too, with `modify`): final
    kFootFailed,
    kClearanceFailed,  ///< it failed the clearance check and the foot errors varied: final
    kFallbackFailed,   ///< the fallback's pose of best clearance failed the clearance check too
    kNoPose,           ///< every pose lay in an excluded neighbourhood
    /// The modification the foot check asked for cannot be made (inverse kinematics: row and
    /// leg in `refusal`): final.
    kModificationRefused,
  };
  Outcome outcome = Outcome::kNoPose;
  std::optional<CheckedMatch> match;  ///< when kMatched
  std::size_t poses = 0;              ///< poses searched (not excluded)
  /// Standard deviation (m) of the foot errors over those poses.
  double foot_spread = 0;
  bool fallback = false;  ///< the search by clearance alone ran
  /// A modified step was checked (Algorithm2Params::modify): the deltas explained the foot
  /// check's failure. Its outcome is the modified step's (kMatched, kFootFailed,
  /// kClearanceFailed, kFallbackFailed or kModificationRefused).
  bool modification_tried = false;
  /// Why the modification was refused (ok otherwise).
  Status refusal;
};

/// The local search of Algorithm 2 around the proposal at (x, y, yaw) with squared PCA error
/// `pca_error`, for `step` on `target`: the poses of Algorithm2Params's search (nearest to the
/// proposal first), except those within exclusion_radius of an origin in `taken`; the pose of
/// least foot error (ties, within 1 µm, to the one nearer to the step's own pose, then to the
/// proposal) must pass the foot check (or, with
/// `modify`, be modified as Algorithm2Params::modify says), and then the clearance check; when
/// the clearance check fails and the foot errors' spread is below informative_spread, of the
/// poses that pass the foot check (with `modify`, modified where needed) the one of largest
/// clearance margin (ties to the nearer) is taken if it passes the clearance check. Each pose's
/// frame height is the step's own moved by its foot offset. Thread-safe; pure but for the
/// step's modification cache.
LocalSearch SearchAround(const PreparedStep& step, const Heightmap& target, double x, double y,
                         double yaw, double pca_error, const Algorithm2Params& params,
                         const std::vector<Eigen::Vector2d>& taken);

/// Where `motion` (a match's rigid motion of its step's states, Match::motion) takes `step`'s
/// own frame: origin moved, yaw turned by the motion's turn about z. Chained placement's pose.
/// Pure.
LocalFrame ChainedFrame(const PreparedStep& step, const Eigen::Isometry3d& motion);

/// What Algorithm 2 made of one step.
struct StepMatches {
  /// Accepted matches in the order they were found (their proposals' ascending PCA error).
  std::vector<CheckedMatch> matches;
  std::size_t proposals = 0;              ///< poses within the PCA cut-off
  std::size_t searched = 0;               ///< proposals searched around (the rest were excluded)
  std::size_t foot_failures = 0;          ///< searches ended by the foot check
  std::size_t clearance_failures = 0;     ///< ended by the clearance check (fallback included)
  std::size_t fallbacks = 0;              ///< searches by clearance alone
  std::size_t fallback_matches = 0;       ///< matches the fallback found
  std::size_t modified_matches = 0;       ///< matches of the step modified
  std::size_t modification_refusals = 0;  ///< searches whose modification was refused
  /// Matches chained placement added (TransferLibraries, Algorithm2Params::chain), after the
  /// others in `matches`.
  std::size_t chained_matches = 0;
};

/// Algorithm 2 on one target terrain: the target's features (TargetFeatures with the
/// parameters' sampling and components) and the matching of steps. Thread-compatible; Match is
/// thread-safe once Prepare has built the tables it needs. The terrain and basis must outlive
/// it.
class Algorithm2Matcher {
 public:
  /// kInvalidArgument for sampling parameters TargetFeatures refuses, components < 1, a
  /// non-positive search step or negative radius, negative thresholds or exclusion radius.
  static StatusOr<Algorithm2Matcher> Create(const Heightmap& target, const PcaBasis& basis,
                                            const Algorithm2Params& params);

  /// TargetFeatures::Prepare: afterwards Match for steps of these headings builds nothing and
  /// may run on several threads at once.
  void Prepare(const std::vector<double>& step_yaws, int threads);

  /// Algorithm 2 for `step`: proposals (TargetFeatures::Candidates with max_pca_error) in
  /// ascending error; each one within exclusion_radius of a match so far is skipped, around each
  /// other one SearchAround, and an accepted match joins the excluded origins; until the
  /// proposals end or max_matches are found. Deterministic.
  StepMatches Match(const PreparedStep& step);

  /// Chained placement (Algorithm2Params::chain): `step` at the frame `at` (ChainedFrame of the
  /// rigid motion of a match of its recorded neighbour) checked as SearchAround checks the pose
  /// of least foot error, that pose alone (no exclusion); when it fails, SearchAround's local
  /// search around it within chain_search_radius and chain_search_yaw. A match gets `chained`
  /// and the error `error`. Thread-safe.
  LocalSearch Chain(const PreparedStep& step, const LocalFrame& at, double error) const;

  const Algorithm2Params& params() const { return params_; }

 private:
  friend LocalSearch SearchAround(const PreparedStep&, const Heightmap&, double, double, double,
                                  double, const Algorithm2Params&,
                                  const std::vector<Eigen::Vector2d>&);
  Algorithm2Matcher(const Heightmap& target, TargetFeatures features,
                    const Algorithm2Params& params);
  // The local search's (dx, dy, dyaw), nearest to the proposal first.
  static std::vector<Eigen::Vector3d> SearchOffsets(const Algorithm2Params& params);
  static LocalSearch Search(const PreparedStep& step, const Heightmap& target, double x, double y,
                            double yaw, double pca_error, const Algorithm2Params& params,
                            const std::vector<Eigen::Vector2d>& taken,
                            const std::vector<Eigen::Vector3d>& offsets);
  const Heightmap* target_;
  TargetFeatures features_;
  Algorithm2Params params_;
  std::vector<Eigen::Vector3d> offsets_;
  std::vector<Eigen::Vector3d> chain_offsets_;  // the chained pose's local search (no (0,0,0))
};

}  // namespace trajlib::dog::transfer
