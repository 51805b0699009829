// Algorithm 2's swept volume and clearance check (thesis 4.5.1, fig 4.13): for each cell of a
// grid in a step's local frame, the lowest point any part of the robot reaches during the step,
// and whether the step still clears the terrain when its frame is placed on a target.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/model.h"
#include "drivers/dog/segmentation.h"
#include "idl/status.h"
#include "server/dog/transfer/local_frame.h"

namespace trajlib::dog::transfer {

/// How the robot is rasterised. The shapes are the simulator's collision shapes
/// (drivers/dog/sim's model): a box trunk, leg links as rods, ball feet.
struct SweptVolumeParams {
  /// Cell size (m) of the grid in the step's frame, > 0. Terrain features narrower than a cell
  /// can fall between the cell centres where the target is sampled.
  double cell = 0.01;
  /// Half sizes (m) of the trunk box, centred on the trunk frame (model.h), each > 0.
  Eigen::Vector3d trunk_half{0.13, 0.05, 0.03};
  /// Radius (m) of the leg links (hip, upper and lower leg, rods along the joint chain), >= 0.
  double link_radius = 0.008;
  /// Radius (m) of the ball feet, >= 0.
  double foot_radius = kFootRadius;
  /// Every row_stride-th row of the step is rasterised, and its last row (>= 1).
  int row_stride = 1;
};

/// The swept volume of one step: a grid of cells in the step's local frame (x fastest), each
/// with the lowest frame z any part of the robot reached above it during the step and that
/// point's clearance over the source terrain (m; negative where a part of the model sank into
/// the terrain, as standing feet may). Cells nothing reaches hold +infinity in both. Immutable
/// after creation; thread-safe to share. A value type.
/// One occupied cell of a volume as the clearance check sees it.
struct VolumeCell {
  double x = 0, y = 0;  ///< centre, frame coordinates (m)
  double lowest = 0;    ///< the lowest point over it, frame z (m)
  double allowed = 0;   ///< min(its source clearance, 0) (m)
};

/// The clearance check's margin of `cells` with their frame placed at `candidate` on `target`
/// (m): the least of (a cell's clearance over the target) − its allowed clearance; +infinity for
/// no cells. Heights beyond the target's edges are its edge heights. Allocates nothing.
double VolumeMargin(const std::vector<VolumeCell>& cells, const Heightmap& target,
                    const LocalFrame& candidate);

class SweptVolume {
 public:
  /// The swept volume of `step` in `frame` (its StepFrame(step.start)) on its own terrain
  /// `source`: every row_stride-th row's trunk box (its bottom face, sampled at half a cell)
  /// and leg links and feet (spheres along the hip, pitch joint, knee and foot centre by forward
  /// kinematics from the recorded joint angles, LegPointsInTrunk, spaced at most half a cell)
  /// put in the world by the row's trunk pose and into the frame. kInvalidArgument for a step
  /// without rows, a non-finite trunk pose or joint angle, or parameters out of range.
  static StatusOr<SweptVolume> OfBehaviour(const BehaviourStep& step, const LocalFrame& frame,
                                           const Heightmap& source,
                                           const SweptVolumeParams& params = {});

  /// The grid: cell (ix, iy) is centred at frame point (x0() + ix · cell(), y0() + iy · cell()).
  double x0() const { return x0_; }
  double y0() const { return y0_; }
  double cell() const { return cell_; }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  /// Lowest frame z (m) and clearance over the source (m) of cell (ix, iy); +infinity where
  /// nothing reaches. No bounds check beyond a debug assert.
  double Lowest(int ix, int iy) const { return lowest_[Index(ix, iy)]; }
  double Clearance(int ix, int iy) const { return clearance_[Index(ix, iy)]; }
  /// Cells something reaches.
  std::size_t occupied() const { return cells_.size(); }
  /// The smallest source clearance over the occupied cells (+infinity when none).
  double MinClearance() const;

  /// The clearance check's margin with the frame placed at `candidate` on `target` (m): over
  /// the occupied cells, the least of (the cell's clearance over the target) − min(its source
  /// clearance, 0). Negative where a cell comes closer to the terrain than it was, or than
  /// touching it when it was clear; +infinity for no cells. Heights beyond the target's edges
  /// are its edge heights. Allocates nothing; pure and thread-safe.
  double Margin(const Heightmap& target, const LocalFrame& candidate) const;

 private:
  using Cell = VolumeCell;
  SweptVolume() = default;
  std::size_t Index(int ix, int iy) const {
    return static_cast<std::size_t>(iy) * static_cast<std::size_t>(nx_) +
           static_cast<std::size_t>(ix);
  }
  double x0_ = 0, y0_ = 0, cell_ = 0;
  int nx_ = 0, ny_ = 0;
  std::vector<double> lowest_, clearance_;
  std::vector<Cell> cells_;  // the occupied ones
};

/// True when no cell's clearance at the candidate is below min(its source clearance, 0) by more
/// than `tolerance` (m): margin >= −tolerance.
inline bool ClearancePasses(double margin, double tolerance) { return margin >= -tolerance; }

}  // namespace trajlib::dog::transfer
