// Algorithm 1's matching (thesis 4.4.1): where on a target terrain each source step's local
// feature fits best, by squared error in PCA space over a sampling of positions and yaws.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <optional>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/stance.h"
#include "idl/status.h"
#include "server/dog/transfer/local_frame.h"
#include "server/dog/transfer/pca_basis.h"

namespace trajlib::dog::transfer {

/// How the target terrain is sampled and when a match counts.
struct MatchParams {
  /// Spacing (m) of the frame origins sampled on the target, on a square grid from its corner.
  double position_step = 0.02;
  /// Spacing (rad) of the sampled yaws: absolute headings k · yaw_step. A step is matched at the
  /// headings within yaw_range of its own (the thesis's θ ∈ [−π/4, π/4]).
  double yaw_step = 0.08726646259971647;  ///< 5°
  double yaw_range = 0.7853981633974483;  ///< π/4
  /// After the grid, a pattern search (moves of 1/2, 1/4, 1/8 of both steps, comparing features
  /// sampled there in PCA space) from each of its 16 lowest errors that lie apart (of its 128
  /// lowest; none within one grid step of a better one) and from its point nearest to
  /// the step's own place among those tied with the lowest, so that the match is finer than the
  /// grid and a true place the grid sampled poorly is not lost to a wrong one it sampled well;
  /// the chosen pose is then refined by moves of 1/16 to 1/64 of the steps, so that its error
  /// measures how the terrains differ rather than how coarsely the pose was sampled.
  bool refine = true;
  /// A step whose best squared error (m², in PCA space: about the sum over the 464 samples of the
  /// squared height difference) exceeds this is discarded. 464 · (1 mm)² by default, calibrated on
  /// the shipped demonstrations (server/dog/transfer/README.md): their true matches (back on their
  /// own, or an unchanged, course) lie below 464 · (0.25 mm)² on rocks and mostly below
  /// 464 · (1 mm)² at a trench's or barrier's edge, matches onto replaced rocks mostly above
  /// 464 · (1.5 mm)².
  double max_error = 464 * 0.001 * 0.001;
  /// Poses whose error lies within this (m²) of the best count as equally good, and of them the
  /// one nearest to where the step was recorded wins: a featureless window (flat ground) fits
  /// everywhere flat equally, and a step whose ground is unchanged stays where it was.
  /// 464 · (0.5 mm)² by default.
  double tie_error = 464 * 0.0005 * 0.0005;
  /// PCA components compared (0: all of the basis's).
  int components = 0;
};

/// A source step to place: its start stance (which gives its frame) and its feature on its own
/// terrain.
struct SourceStep {
  Stance start;
  LocalFrame frame;  ///< StepFrame(start)
  Feature feature;   ///< SampleFeature(source terrain, frame)
  double feature_mean = 0;
};

/// The SourceStep of a step starting from `start` on `terrain`. kInvalidArgument when the stance
/// has no frame (StepFrame) or the frame's origin lies off the terrain. A window that reaches
/// beyond the terrain's edge sees the edge heights there (Heightmap's clamping: the ground
/// around a course continues flat-edged), so that the first and last steps of a course, whose
/// windows reach past its ends, can be matched too.
StatusOr<SourceStep> MakeSourceStep(const Heightmap& terrain, const Stance& start);

/// Where a step fits on the target.
struct Match {
  LocalFrame frame;  ///< the matched frame; origin z moved by the difference of feature means
  double error = 0;  ///< squared distance in PCA space, m²
  /// The rigid motion that moves the step's states onto the match: FrameMotion(source, frame).
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
};

/// Most frame origins a target's grid may have (a 10 m x 4 m terrain at 2 cm): each sampled yaw's
/// table holds the origins' projections, 25.6 MB for 32 components.
inline constexpr std::size_t kMaxTargetOrigins = 100'000;

/// A target terrain's features, sampled on MatchParams's grid of origins (every grid point on the
/// terrain; windows past its edge see the edge heights) for each yaw and projected into the basis,
/// computed per yaw on first need or all at once by Prepare. Thread-compatible; Best is also
/// thread-safe once Prepare has built the tables it needs. The terrain and basis must outlive it.
class TargetFeatures {
 public:
  /// kInvalidArgument for non-positive steps or a negative range or threshold, and for a grid of
  /// more than kMaxTargetOrigins origins.
  static StatusOr<TargetFeatures> Create(const Heightmap& terrain, const PcaBasis& basis,
                                         const MatchParams& params);
  TargetFeatures(TargetFeatures&&) noexcept;
  TargetFeatures& operator=(TargetFeatures&&) noexcept;
  ~TargetFeatures();

  /// Builds the tables of every heading the steps of headings `step_yaws` (rad) are compared at,
  /// on `threads` threads (this one and threads − 1 more). Afterwards Best for such a step builds
  /// nothing and may run on several threads at once (Prepare itself may not).
  void Prepare(const std::vector<double>& step_yaws, int threads);

  /// The best match of `step` over the sampled origins and the yaws within yaw_range of the
  /// step's own, refined when asked; none when the best error exceeds max_error. `best_error`,
  /// when given, gets the best error even when it is too large, for calibrating the threshold.
  /// Builds the tables it lacks (not thread-safe then; see Prepare).
  std::optional<Match> Best(const SourceStep& step, double* best_error = nullptr);

  /// Yaw tables built so far, and the origins in each (for reports).
  int yaw_tables() const;
  std::size_t origins_per_table() const;

  /// A sampled pose (Algorithm 2's candidates): frame origin (x, y) on the grid (m), absolute
  /// heading `yaw` (rad, a multiple of yaw_step), or the step's own recorded pose, and its
  /// squared PCA error (m², as Best's).
  struct Candidate {
    double x = 0, y = 0, yaw = 0;
    double error = 0;
  };
  /// Every sampled pose of `step` (the origins, at the headings within yaw_range of the step's
  /// own, as Best compares, and the step's own recorded pose, off the grid) whose error is at
  /// most `max_error`, in ascending error by tiers of
  /// MatchParams::tie_error (the exact error when it is 0), within a tier nearest to the step's
  /// own pose first (position, heading 1 rad as 1 mm; then table order): Algorithm 2's
  /// proposals, unrefined. MatchParams's max_error is not consulted. Builds the tables it lacks
  /// (not thread-safe then; see Prepare).
  std::vector<Candidate> Candidates(const SourceStep& step, double max_error);

 private:
  struct Impl;
  explicit TargetFeatures(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace trajlib::dog::transfer
