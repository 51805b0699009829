// A library in memory as a nearest-neighbour policy.
#include "server/core/policy_library.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "idl/segment_id.h"

namespace trajlib::core {

PolicyLibrary::~PolicyLibrary() = default;

StatusOr<std::unique_ptr<PolicyLibrary>> PolicyLibrary::Build(const records::LibraryFile& file,
                                                              const PolicyLibraryOptions& options) {
  std::unique_ptr<PolicyLibrary> lib(new PolicyLibrary());
  const records::Library& info = file.library();
  lib->name_ = info.name();
  lib->robot_ = info.robot();
  lib->info_ = info;
  lib->options_ = options;
  lib->action_dim_ = info.action_dim();
  if (lib->action_dim_ < 1 || lib->action_dim_ > kMaxDim) {
    return Status::InvalidArgument("library '" + info.name() + "': action dimension " +
                                   std::to_string(lib->action_dim_) + " is not in 1..64");
  }
  auto metric = Metric::Make(info.metric(), info.state_dim());
  if (!metric.ok()) return metric.status().WithContext("library '" + info.name() + "'");
  lib->metric_ = *metric;
  auto tracking = Tracking::Make(info.tracking(), lib->metric_, lib->action_dim_);
  if (!tracking.ok()) return tracking.status().WithContext("library '" + info.name() + "'");
  lib->tracking_ = std::move(*tracking);

  SegmentColumns columns;
  for (const records::Trajectory& t : file.trajectories()) {
    TRAJLIB_RETURN_IF_ERROR(lib->AddColumns(t, &columns));
  }
  // Segment ids must ascend for Find(); trajectories normally arrive ordered by id.
  if (!std::is_sorted(columns.ids.begin(), columns.ids.end())) {
    return Status::InvalidArgument("library '" + info.name() +
                                   "': trajectories are not ordered by id");
  }
  auto snap = std::make_shared<Snapshot>();
  snap->base = SegmentBlock::Build(&lib->metric_, lib->action_dim_, std::move(columns));
  snap->delta = SegmentBlock::Build(&lib->metric_, lib->action_dim_, {});
  snap->trajectories = static_cast<size_t>(file.trajectories_size());
  snap->version = info.version();
  lib->snapshot_.store(std::move(snap));
  return lib;
}

Status PolicyLibrary::CheckTrajectory(const records::Trajectory& t, std::string_view label) const {
  const uint32_t dim = metric_.dim();
  std::string where = "library '" + name_ + "' ";
  if (label.empty()) {
    where.append("trajectory ").append(std::to_string(t.id()));
  } else {
    where.append(label);
  }
  if (t.state_dim() != dim || t.action_dim() != action_dim_) {
    return Status::InvalidArgument(where + ": dimensions " + std::to_string(t.state_dim()) + "/" +
                                   std::to_string(t.action_dim()) + ", library takes " +
                                   std::to_string(dim) + "/" + std::to_string(action_dim_));
  }
  const size_t n = static_cast<size_t>(t.states_size()) / dim;
  if (static_cast<size_t>(t.states_size()) != n * dim ||
      static_cast<size_t>(t.actions_size()) != n * action_dim_) {
    return Status::InvalidArgument(where + ": states and actions do not hold whole segments");
  }
  if ((t.discounts_size() != 0 && static_cast<size_t>(t.discounts_size()) != n) ||
      (t.penalties_size() != 0 && static_cast<size_t>(t.penalties_size()) != n)) {
    return Status::InvalidArgument(where + ": discounts/penalties do not match its segments");
  }
  std::array<double, kMaxDim> scaled{};
  for (size_t i = 0; i < n; ++i) {
    metric_.Scale(t.states().data() + i * dim, scaled.data());
    for (uint32_t j = 0; j < dim; ++j) {
      if (!std::isfinite(scaled[j])) {
        return Status::InvalidArgument(where + ": state " + std::to_string(i) + "[" +
                                       std::to_string(j) +
                                       "] is not finite or too large for the library's metric");
      }
    }
  }
  return Status::Ok();
}

Status PolicyLibrary::AddColumns(const records::Trajectory& t, SegmentColumns* columns) const {
  TRAJLIB_RETURN_IF_ERROR(CheckTrajectory(t));
  if (t.id() == 0 || t.id() > kMaxTrajectoryId) {
    return Status::InvalidArgument("library '" + name_ + "' trajectory " + std::to_string(t.id()) +
                                   ": trajectory id out of range");
  }
  const uint32_t dim = metric_.dim();
  const size_t n = static_cast<size_t>(t.states_size()) / dim;
  std::array<double, kMaxDim> scaled{};
  for (size_t i = 0; i < n; ++i) {
    metric_.Scale(t.states().data() + i * dim, scaled.data());
    columns->points.insert(columns->points.end(), scaled.begin(), scaled.begin() + dim);
    columns->actions.insert(columns->actions.end(), t.actions().begin() + i * action_dim_,
                            t.actions().begin() + (i + 1) * action_dim_);
    columns->ids.push_back(SegmentId(t.id(), static_cast<uint32_t>(i)));
    columns->discounts.push_back(t.discounts_size() ? t.discounts(static_cast<int>(i)) : 0.0);
    columns->penalties.push_back(t.penalties_size() ? t.penalties(static_cast<int>(i)) : 0.0);
  }
  return Status::Ok();
}

Status PolicyLibrary::CheckState(std::span<const double> state) const {
  if (state.size() != metric_.dim()) {
    return Status::InvalidArgument("state has " + std::to_string(state.size()) +
                                   " numbers; library '" + name_ + "' takes " +
                                   std::to_string(metric_.dim()));
  }
  for (size_t i = 0; i < state.size(); ++i) {
    if (!std::isfinite(state[i])) {
      return Status::InvalidArgument("state[" + std::to_string(i) + "] is " +
                                     (std::isnan(state[i]) ? "NaN" : "infinite"));
    }
  }
  return Status::Ok();
}

Status PolicyLibrary::ScaleState(std::span<const double> state, double* scaled) const {
  TRAJLIB_RETURN_IF_ERROR(CheckState(state));
  metric_.Scale(state.data(), scaled);
  for (size_t i = 0; i < state.size(); ++i) {
    if (!std::isfinite(scaled[i])) {
      return Status::InvalidArgument("state[" + std::to_string(i) + "] is too large for library '" +
                                     name_ + "''s metric");
    }
  }
  return Status::Ok();
}

Status PolicyLibrary::Answer(const Nearest& best, const double* scaled_query,
                             PolicyAnswer* answer) const {
  answer->action_dim = action_dim_;
  std::copy_n(best.block->action(best.index), action_dim_, answer->action.begin());
  tracking_.Apply(best.block->point(best.index), scaled_query, answer->action.data());
  for (uint32_t i = 0; i < action_dim_; ++i) {
    if (!std::isfinite(answer->action[i])) {
      return Status::InvalidArgument("library '" + name_ +
                                     "': the tracking correction overflows at this state");
    }
  }
  answer->segment = best.block->id(best.index);
  answer->distance = best.distance;
  return Status::Ok();
}

Status PolicyLibrary::Query(std::span<const double> state, PolicyAnswer* answer) const {
  return Search(state, /*linear=*/false, answer);
}

Status PolicyLibrary::QueryLinear(std::span<const double> state, PolicyAnswer* answer) const {
  return Search(state, /*linear=*/true, answer);
}

Status PolicyLibrary::Search(std::span<const double> state, bool linear,
                             PolicyAnswer* answer) const {
  std::array<double, kMaxDim> scaled;
  TRAJLIB_RETURN_IF_ERROR(ScaleState(state, scaled.data()));
  const std::shared_ptr<const Snapshot> snap = snapshot_.load(std::memory_order_acquire);
  if (snap->pairs() == 0) return Status::FailedPrecondition("library '" + name_ + "' is empty");
  Nearest best;
  for (const SegmentBlock* block : {snap->base.get(), snap->delta.get()}) {
    if (linear) {
      block->SearchLinear(scaled.data(), &best);
    } else {
      block->Search(scaled.data(), &best);
    }
  }
  if (best.block == nullptr || !std::isfinite(best.distance)) {
    // Every distance overflowed: the state is finite but beyond the metric's range.
    return Status::InvalidArgument("the state is too far from every state of library '" + name_ +
                                   "': its distance overflows");
  }
  return Answer(best, scaled.data(), answer);
}

Status PolicyLibrary::QueryExcluding(std::span<const double> state, uint64_t excluded,
                                     PolicyAnswer* answer) const {
  std::array<double, kMaxDim> scaled;
  TRAJLIB_RETURN_IF_ERROR(ScaleState(state, scaled.data()));
  const std::shared_ptr<const Snapshot> snap = snapshot_.load(std::memory_order_acquire);
  Nearest best;
  for (const SegmentBlock* block : {snap->base.get(), snap->delta.get()}) {
    for (size_t i = 0; i < block->size(); ++i) {
      if (block->id(i) == excluded) continue;
      const double d = block->EffectiveDistance(i, scaled.data());
      if (d < best.distance || (d == best.distance && best.block != nullptr &&
                                block->id(i) > best.block->id(best.index))) {
        best = {d, block, static_cast<uint32_t>(i)};
      }
    }
  }
  if (best.block == nullptr || !std::isfinite(best.distance)) {
    return Status::FailedPrecondition("library '" + name_ + "' has no segment besides " +
                                      std::to_string(excluded) +
                                      " (or the state is too far for its metric)");
  }
  return Answer(best, scaled.data(), answer);
}

StatusOr<double> PolicyLibrary::SegmentDistance(std::span<const double> state,
                                                uint64_t segment) const {
  std::array<double, kMaxDim> scaled;
  TRAJLIB_RETURN_IF_ERROR(ScaleState(state, scaled.data()));
  const std::shared_ptr<const Snapshot> snap = snapshot_.load(std::memory_order_acquire);
  for (const SegmentBlock* block : {snap->base.get(), snap->delta.get()}) {
    const int64_t i = block->Find(segment);
    if (i >= 0) return block->EffectiveDistance(static_cast<size_t>(i), scaled.data());
  }
  return Status::NotFound("library '" + name_ + "' has no segment " + std::to_string(segment));
}

Status PolicyLibrary::Append(const std::vector<records::Trajectory>& trajectories,
                             uint64_t version) {
  std::lock_guard<std::mutex> lock(writer_);
  const std::shared_ptr<const Snapshot> old = snapshot_.load(std::memory_order_acquire);
  SegmentColumns added;
  for (const records::Trajectory& t : trajectories) TRAJLIB_RETURN_IF_ERROR(AddColumns(t, &added));
  const uint64_t last = old->pairs() == 0        ? 0
                        : old->delta->size() > 0 ? old->delta->id(old->delta->size() - 1)
                                                 : old->base->id(old->base->size() - 1);
  if (!added.ids.empty() &&
      (added.ids.front() <= last || !std::is_sorted(added.ids.begin(), added.ids.end()))) {
    return Status::InvalidArgument("library '" + name_ +
                                   "': appended trajectory ids must be new and ascending");
  }
  auto snap = std::make_shared<Snapshot>();
  snap->trajectories = old->trajectories + trajectories.size();
  snap->version = version;
  const size_t delta_size = old->delta->size() + added.size();
  if (delta_size > std::max(options_.min_merge, old->base->size() / options_.merge_ratio)) {
    SegmentColumns all;
    old->base->AppendTo(&all);
    old->delta->AppendTo(&all);
    all.Append(added);
    snap->base = SegmentBlock::Build(&metric_, action_dim_, std::move(all));
    snap->delta = SegmentBlock::Build(&metric_, action_dim_, {});
  } else {
    SegmentColumns delta;
    old->delta->AppendTo(&delta);
    delta.Append(added);
    snap->base = old->base;
    snap->delta = SegmentBlock::Build(&metric_, action_dim_, std::move(delta));
  }
  Publish(std::move(snap));
  return Status::Ok();
}

void PolicyLibrary::Publish(std::shared_ptr<const Snapshot> next) {
  std::shared_ptr<const Snapshot> old =
      snapshot_.exchange(std::move(next), std::memory_order_acq_rel);
  // A query that loaded `old` may still hold it; if it dropped the last reference it would free
  // the old trees inside the query. Keep it here instead and free, now, those no query holds.
  retired_.push_back(std::move(old));
  std::erase_if(retired_, [](const auto& s) { return s.use_count() == 1; });
}

StatusOr<SegmentFactors> PolicyLibrary::GetSegment(uint64_t segment) const {
  const std::shared_ptr<const Snapshot> snap = snapshot_.load(std::memory_order_acquire);
  for (const SegmentBlock* block : {snap->base.get(), snap->delta.get()}) {
    const int64_t i = block->Find(segment);
    if (i >= 0) return SegmentFactors{segment, block->discount(i), block->penalty(i)};
  }
  return Status::NotFound("library '" + name_ + "' has no segment " + std::to_string(segment));
}

Status PolicyLibrary::SetSegments(std::span<const SegmentFactors> changes, uint64_t version) {
  std::lock_guard<std::mutex> lock(writer_);
  const std::shared_ptr<const Snapshot> old = snapshot_.load(std::memory_order_acquire);
  struct Where {
    SegmentBlock* block;
    int64_t index;
  };
  std::vector<Where> where;
  where.reserve(changes.size());
  for (const SegmentFactors& c : changes) {
    Where w{nullptr, -1};
    for (SegmentBlock* block : {old->base.get(), old->delta.get()}) {
      const int64_t i = block->Find(c.segment);
      if (i >= 0) w = {block, i};
    }
    if (w.block == nullptr) {
      return Status::NotFound("library '" + name_ + "' has no segment " +
                              std::to_string(c.segment));
    }
    if (!std::isfinite(c.discount) || !std::isfinite(c.penalty) || c.discount < 0 ||
        c.penalty < 0) {
      return Status::InvalidArgument("discount and penalty must be finite and non-negative");
    }
    where.push_back(w);
  }
  for (size_t k = 0; k < changes.size(); ++k) {
    where[k].block->SetFactors(static_cast<size_t>(where[k].index), changes[k].discount,
                               changes[k].penalty);
  }
  auto snap = std::make_shared<Snapshot>(*old);
  snap->version = version;
  Publish(std::move(snap));
  return Status::Ok();
}

records::Library PolicyLibrary::info() const {
  std::lock_guard<std::mutex> lock(writer_);
  records::Library r = info_;
  r.set_version(version());
  return r;
}

uint64_t PolicyLibrary::version() const { return snapshot_.load()->version; }
size_t PolicyLibrary::pairs() const { return snapshot_.load()->pairs(); }
size_t PolicyLibrary::trajectories() const { return snapshot_.load()->trajectories; }

}  // namespace trajlib::core
