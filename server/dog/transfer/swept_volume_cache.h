// The swept-volume cache of modified behaviours (thesis 4.5.1): with every stance's delta
// discretised, the swept volume of a modified step is the union of the body's volume (the trunk
// does not change) and one volume per leg and stance-to-stance segment (which depends only on the
// deltas of the stances it leaves and lands in); segment volumes are cached per delta pair, and
// complete volumes in a trie keyed by the whole delta configuration.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/segmentation.h"
#include "idl/status.h"
#include "server/dog/transfer/behaviour_modification.h"
#include "server/dog/transfer/foot_check.h"
#include "server/dog/transfer/local_frame.h"
#include "server/dog/transfer/swept_samples.h"
#include "server/dog/transfer/swept_volume.h"

namespace trajlib::dog::transfer {

/// A complete swept volume on a fixed grid in a step's frame, with each occupied cell's allowed
/// clearance: min(its clearance over the source terrain, 0), as SweptVolume's. Immutable; a
/// value type; thread-safe to share.
class CheckedVolume {
 public:
  /// `grid`'s occupied cells; `source_height[i]` is the source terrain's height (m) under cell
  /// i's centre with the grid's frame at `frame_z` (the frame origin's height, m).
  CheckedVolume(LowestGrid grid, const std::vector<double>& source_height, double frame_z);
  /// SweptVolume::Margin's rule: over the occupied cells, the least clearance over `target` with
  /// the frame at `candidate` minus the allowed clearance (m); +infinity for no cells.
  /// Allocates nothing; pure.
  double Margin(const Heightmap& target, const LocalFrame& candidate) const;
  /// The smallest clearance over the source of an occupied cell (+infinity for none).
  double MinClearance() const { return min_clearance_; }
  const LowestGrid& grid() const { return grid_; }
  std::size_t occupied() const { return cells_.size(); }

 private:
  using Cell = VolumeCell;
  LowestGrid grid_;
  std::vector<Cell> cells_;
  double min_clearance_;
};

/// Hits and misses of the two caches.
struct SweptVolumeCacheCounts {
  std::size_t volume_hits = 0;     ///< complete volumes found in the trie
  std::size_t volume_misses = 0;   ///< complete volumes assembled (or recomputed, uncached)
  std::size_t segment_hits = 0;    ///< segment volumes found
  std::size_t segment_misses = 0;  ///< segment volumes computed
  double HitRate() const {
    const std::size_t n = volume_hits + volume_misses;
    return n == 0 ? 0.0 : static_cast<double>(volume_hits) / static_cast<double>(n);
  }
};

/// The modified versions of one demonstrated step and their swept volumes. Thread-safe: Get
/// serialises on one mutex (the work of a miss is done under it).
class SweptVolumeCache {
 public:
  /// One delta configuration's modified step.
  struct Entry {
    /// Ok, or why the configuration cannot be made: ModifyRows's inverse-kinematics failure
    /// (row and leg) or a configuration of the wrong size or out of range (kInvalidArgument).
    Status status;
    /// The modified step's foot points (BehaviourFootPoints' order, in the step's frame, by
    /// forward kinematics of the modified angles), each with the ORIGINAL point's height over
    /// the source: the height the behaviour needs, so that EvaluateFeet on a target measures
    /// how well the modified feet meet it.
    std::vector<FootPoint> feet;
    /// Its swept volume on the cache's grid (clearance over the source terrain). Set when ok.
    std::optional<CheckedVolume> volume;
  };

  /// The cache of `step` (StepFrame(step.start) is `frame`, `feet` its BehaviourFootPoints on
  /// `source`), rasterised with `volume`'s shapes on a grid covering the unmodified step's
  /// samples widened by max_delta + 2 cells on every side (a sample beyond still counts in the
  /// edge cell). With `cache` false nothing is kept: every Get recomputes the modified step
  /// from scratch (ModifyRows, the whole robot rasterised), the baseline the cache is measured
  /// against. kInvalidArgument for a step without rows, feet not matching its stances, bad
  /// parameters or a non-finite row. Copies the rows it needs; `source` is read only here.
  static StatusOr<std::unique_ptr<SweptVolumeCache>> Create(
      const BehaviourStep& step, const LocalFrame& frame, const Heightmap& source,
      const std::vector<FootPoint>& feet, const ModificationParams& modification,
      const SweptVolumeParams& volume = {}, bool cache = true);

  /// The modified step for the configuration `steps` (one integer per stance, StepStances
  /// order: delta = steps[k] · delta_step, |steps[k]| <= MaxDeltaSteps): from the trie (a hit),
  /// or assembled (a miss: each segment's volume from its cache or computed, their union with
  /// the body's, the foot points) and stored, failures included. Never null.
  std::shared_ptr<const Entry> Get(const std::vector<int>& steps);

  /// The union the trie must hold, computed without any cache: ModifyRows with the
  /// configuration's deltas and every rasterised row's trunk and legs on the cache's grid.
  /// ModifyRows's errors. Pure.
  StatusOr<LowestGrid> Recompute(const std::vector<int>& steps) const;

  const std::vector<StanceSpan>& stances() const { return stances_; }
  const ModificationParams& params() const { return modification_; }
  /// The body's volume (the trunk over the rasterised rows): the grid's geometry.
  const LowestGrid& body() const { return body_; }
  SweptVolumeCacheCounts counts() const;

 private:
  struct Piece {  // one segment's volume for one delta pair
    Status status;
    std::vector<std::pair<std::uint32_t, double>> cells;  // (grid index, lowest z)
  };
  struct Node {
    std::vector<std::unique_ptr<Node>> children;  // 2 · MaxDeltaSteps + 1, made on first need
    std::shared_ptr<const Entry> entry;
  };
  SweptVolumeCache() = default;
  Status CheckSteps(const std::vector<int>& steps) const;
  std::shared_ptr<const Piece> SegmentPiece(std::size_t segment, int a, int b);
  std::shared_ptr<const Entry> Assemble(const std::vector<int>& steps);
  std::shared_ptr<const Entry> FromScratch(const std::vector<int>& steps) const;
  // The modified foot points for `deltas`, or the first inverse-kinematics failure.
  Status ModifiedFeet(const std::vector<double>& deltas, std::vector<FootPoint>* out) const;
  std::vector<double> Deltas(const std::vector<int>& steps) const;

  BehaviourStep step_;  // rows and start
  LocalFrame frame_;
  Eigen::Isometry3d to_frame_ = Eigen::Isometry3d::Identity();
  ModificationParams modification_;
  SweptVolumeParams volume_;
  bool cache_ = true;
  std::vector<FootPoint> feet_;
  std::vector<StanceSpan> stances_;
  std::vector<LegSegment> segments_;
  std::vector<double> source_height_;  // per grid cell
  LowestGrid body_;
  std::vector<std::map<std::pair<int, int>, std::shared_ptr<const Piece>>> pieces_;
  Node root_;
  mutable std::mutex mu_;
  SweptVolumeCacheCounts counts_;
};

}  // namespace trajlib::dog::transfer
