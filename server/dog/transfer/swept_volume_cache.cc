// The swept-volume cache of modified behaviours (see swept_volume_cache.h).
#include "server/dog/transfer/swept_volume_cache.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "drivers/dog/kinematics.h"

namespace trajlib::dog::transfer {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

CheckedVolume::CheckedVolume(LowestGrid grid, const std::vector<double>& source_height,
                             double frame_z)
    : grid_(std::move(grid)), min_clearance_(kInf) {
  for (int iy = 0; iy < grid_.ny; ++iy) {
    for (int ix = 0; ix < grid_.nx; ++ix) {
      const std::size_t i = grid_.Index(ix, iy);
      const double z = grid_.lowest[i];
      if (!std::isfinite(z)) continue;
      const double clearance = frame_z + z - source_height[i];
      min_clearance_ = std::min(min_clearance_, clearance);
      cells_.push_back(
          {grid_.x0 + ix * grid_.cell, grid_.y0 + iy * grid_.cell, z, std::min(clearance, 0.0)});
    }
  }
}

double CheckedVolume::Margin(const Heightmap& target, const LocalFrame& candidate) const {
  return VolumeMargin(cells_, target, candidate);
}

StatusOr<std::unique_ptr<SweptVolumeCache>> SweptVolumeCache::Create(
    const BehaviourStep& step, const LocalFrame& frame, const Heightmap& source,
    const std::vector<FootPoint>& feet, const ModificationParams& modification,
    const SweptVolumeParams& volume, bool cache) {
  TRAJLIB_RETURN_IF_ERROR(CheckModificationParams(modification));
  // The unmodified volume validates the step and the shapes.
  TRAJLIB_RETURN_IF_ERROR(SweptVolume::OfBehaviour(step, frame, source, volume).status());
  std::unique_ptr<SweptVolumeCache> c(new SweptVolumeCache());
  c->step_.rows = step.rows;
  c->step_.start = step.start;
  c->frame_ = frame;
  c->to_frame_ = frame.Pose().inverse();
  c->modification_ = modification;
  c->volume_ = volume;
  c->cache_ = cache;
  c->feet_ = feet;
  c->stances_ = StepStances(step);
  if (feet.size() != 2 * c->stances_.size()) {
    return Status::InvalidArgument("swept-volume cache: " + std::to_string(feet.size()) +
                                   " foot points for " + std::to_string(c->stances_.size()) +
                                   " stances");
  }
  c->segments_ = LegSegments(c->stances_, step.rows.size());
  c->pieces_.resize(c->segments_.size());
  // The grid: the unmodified samples' extent, widened.
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(kInf), hi = Eigen::Vector2d::Constant(-kInf);
  auto extent = [&](const Eigen::Vector3d& p, double r) {
    lo = lo.cwiseMin(p.head<2>() - Eigen::Vector2d::Constant(r));
    hi = hi.cwiseMax(p.head<2>() + Eigen::Vector2d::Constant(r));
  };
  ForEachRasterRow(step.rows.size(), volume.row_stride, [&](std::size_t r) {
    const Eigen::Isometry3d trunk = c->to_frame_ * TrunkPose(step.rows[r]);
    ForEachTrunkSample(trunk, volume, extent);
    for (Leg leg : kAllLegs) {
      ForEachLegSample(trunk, leg, step.rows[r].q.segment<3>(JointIndex(leg, kHipRoll)), volume,
                       extent);
    }
  });
  TRAJLIB_RETURN_IF_ERROR(CheckSweptSpan(lo, hi));
  const double pad = modification.max_delta + 2 * volume.cell;
  lo -= Eigen::Vector2d::Constant(pad);
  hi += Eigen::Vector2d::Constant(pad);
  c->body_ = LowestGrid::Empty(lo.x() + 0.5 * volume.cell, lo.y() + 0.5 * volume.cell, volume.cell,
                               static_cast<int>(std::ceil((hi.x() - lo.x()) / volume.cell)) + 1,
                               static_cast<int>(std::ceil((hi.y() - lo.y()) / volume.cell)) + 1);
  ForEachRasterRow(step.rows.size(), volume.row_stride, [&](std::size_t r) {
    ForEachTrunkSample(c->to_frame_ * TrunkPose(step.rows[r]), volume,
                       [&](const Eigen::Vector3d& p, double rad) { c->body_.Add(p, rad); });
  });
  c->source_height_.resize(c->body_.lowest.size());
  for (int iy = 0; iy < c->body_.ny; ++iy) {
    for (int ix = 0; ix < c->body_.nx; ++ix) {
      const Eigen::Vector3d world = frame.ToWorld(
          Eigen::Vector3d(c->body_.x0 + ix * volume.cell, c->body_.y0 + iy * volume.cell, 0));
      c->source_height_[c->body_.Index(ix, iy)] = source.Height(world.x(), world.y());
    }
  }
  return c;
}

Status SweptVolumeCache::CheckSteps(const std::vector<int>& steps) const {
  if (steps.size() != stances_.size()) {
    return Status::InvalidArgument("swept-volume cache: " + std::to_string(steps.size()) +
                                   " deltas for " + std::to_string(stances_.size()) + " stances");
  }
  const int n = MaxDeltaSteps(modification_);
  for (std::size_t k = 0; k < steps.size(); ++k) {
    if (std::abs(steps[k]) > n) {
      return Status::InvalidArgument("swept-volume cache: stance " + std::to_string(k) + " (leg " +
                                     std::string(LegName(stances_[k].leg)) + ") moves by " +
                                     std::to_string(steps[k] * modification_.delta_step) +
                                     " m, beyond the bound of " +
                                     std::to_string(modification_.max_delta) + " m");
    }
  }
  return Status::Ok();
}

std::vector<double> SweptVolumeCache::Deltas(const std::vector<int>& steps) const {
  std::vector<double> d;
  for (int s : steps) d.push_back(s * modification_.delta_step);
  return d;
}

Status SweptVolumeCache::ModifiedFeet(const std::vector<double>& deltas,
                                      std::vector<FootPoint>* out) const {
  out->clear();
  for (std::size_t k = 0; k < stances_.size(); ++k) {
    const StanceSpan& s = stances_[k];
    for (std::size_t r : {s.first_row, s.last_row}) {
      const RecordingRow& row = step_.rows[r];
      TRAJLIB_ASSIGN_OR_RETURN(const Eigen::Vector3d q, ShiftedLegAngles(row, r, s.leg, deltas[k]));
      FootPoint p = feet_[out->size()];
      p.local = frame_.ToLocal(FootPosition(TrunkPose(row), s.leg, q));
      out->push_back(p);
    }
  }
  return Status::Ok();
}

std::shared_ptr<const SweptVolumeCache::Piece> SweptVolumeCache::SegmentPiece(std::size_t segment,
                                                                              int a, int b) {
  auto& map = pieces_[segment];
  const auto key = std::make_pair(a, b);
  if (const auto it = map.find(key); it != map.end()) {
    ++counts_.segment_hits;
    return it->second;
  }
  ++counts_.segment_misses;
  const LegSegment& seg = segments_[segment];
  const double da = a * modification_.delta_step, db = b * modification_.delta_step;
  auto piece = std::make_shared<Piece>();
  // Every row's inverse kinematics (a failure anywhere refuses the configuration), the
  // rasterised rows' spheres.
  std::vector<Eigen::Vector3d> q(seg.end - seg.begin);
  for (std::size_t r = seg.begin; r < seg.end; ++r) {
    StatusOr<Eigen::Vector3d> angles =
        ShiftedLegAngles(step_.rows[r], r, seg.leg, SegmentDelta(seg, step_.rows, r, da, db));
    if (!angles.ok()) {
      piece->status = angles.status();
      map.emplace(key, piece);
      return piece;
    }
    q[r - seg.begin] = *angles;
  }
  LowestGrid grid = LowestGrid::Empty(body_.x0, body_.y0, body_.cell, body_.nx, body_.ny);
  ForEachRasterRow(step_.rows.size(), volume_.row_stride, [&](std::size_t r) {
    if (r < seg.begin || r >= seg.end) return;
    ForEachLegSample(to_frame_ * TrunkPose(step_.rows[r]), seg.leg, q[r - seg.begin], volume_,
                     [&](const Eigen::Vector3d& p, double rad) { grid.Add(p, rad); });
  });
  for (std::size_t i = 0; i < grid.lowest.size(); ++i) {
    if (std::isfinite(grid.lowest[i])) {
      piece->cells.emplace_back(static_cast<std::uint32_t>(i), grid.lowest[i]);
    }
  }
  map.emplace(key, piece);
  return piece;
}

std::shared_ptr<const SweptVolumeCache::Entry> SweptVolumeCache::Assemble(
    const std::vector<int>& steps) {
  auto entry = std::make_shared<Entry>();
  LowestGrid grid = body_;
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    const LegSegment& seg = segments_[s];
    const int a = seg.before < 0 ? 0 : steps[static_cast<std::size_t>(seg.before)];
    const int b = seg.after < 0 ? 0 : steps[static_cast<std::size_t>(seg.after)];
    if (seg.begin == seg.end) continue;
    const std::shared_ptr<const Piece> piece = SegmentPiece(s, a, b);
    if (!piece->status.ok()) {
      entry->status = piece->status;
      return entry;
    }
    for (const auto& [i, z] : piece->cells) grid.lowest[i] = std::min(grid.lowest[i], z);
  }
  entry->status = ModifiedFeet(Deltas(steps), &entry->feet);
  if (entry->status.ok()) {
    entry->volume.emplace(std::move(grid), source_height_, frame_.origin.z());
  }
  return entry;
}

std::shared_ptr<const SweptVolumeCache::Entry> SweptVolumeCache::FromScratch(
    const std::vector<int>& steps) const {
  auto entry = std::make_shared<Entry>();
  StatusOr<LowestGrid> grid = Recompute(steps);
  if (!grid.ok()) {
    entry->status = grid.status();
    return entry;
  }
  entry->status = ModifiedFeet(Deltas(steps), &entry->feet);
  if (entry->status.ok())
    entry->volume.emplace(std::move(*grid), source_height_, frame_.origin.z());
  return entry;
}

StatusOr<LowestGrid> SweptVolumeCache::Recompute(const std::vector<int>& steps) const {
  TRAJLIB_RETURN_IF_ERROR(CheckSteps(steps));
  TRAJLIB_ASSIGN_OR_RETURN(const std::vector<RecordingRow> rows,
                           ModifyRows(step_, stances_, Deltas(steps), modification_));
  LowestGrid grid = LowestGrid::Empty(body_.x0, body_.y0, body_.cell, body_.nx, body_.ny);
  auto add = [&](const Eigen::Vector3d& p, double r) { grid.Add(p, r); };
  ForEachRasterRow(rows.size(), volume_.row_stride, [&](std::size_t r) {
    const Eigen::Isometry3d trunk = to_frame_ * TrunkPose(rows[r]);
    ForEachTrunkSample(trunk, volume_, add);
    for (Leg leg : kAllLegs) {
      ForEachLegSample(trunk, leg, rows[r].q.segment<3>(JointIndex(leg, kHipRoll)), volume_, add);
    }
  });
  return grid;
}

std::shared_ptr<const SweptVolumeCache::Entry> SweptVolumeCache::Get(
    const std::vector<int>& steps) {
  if (Status bad = CheckSteps(steps); !bad.ok()) {
    auto entry = std::make_shared<Entry>();
    entry->status = std::move(bad);
    return entry;
  }
  std::lock_guard<std::mutex> lock(mu_);
  if (!cache_) {
    ++counts_.volume_misses;
    return FromScratch(steps);
  }
  const std::size_t width = static_cast<std::size_t>(2 * MaxDeltaSteps(modification_) + 1);
  const int n = MaxDeltaSteps(modification_);
  Node* node = &root_;
  for (int s : steps) {
    if (node->children.empty()) node->children.resize(width);
    std::unique_ptr<Node>& child = node->children[static_cast<std::size_t>(s + n)];
    if (!child) child = std::make_unique<Node>();
    node = child.get();
  }
  if (node->entry) {
    ++counts_.volume_hits;
    return node->entry;
  }
  ++counts_.volume_misses;
  node->entry = Assemble(steps);
  return node->entry;
}

SweptVolumeCacheCounts SweptVolumeCache::counts() const {
  std::lock_guard<std::mutex> lock(mu_);
  return counts_;
}

}  // namespace trajlib::dog::transfer
