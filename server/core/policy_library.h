// A library in memory as a nearest-neighbour policy: state -> action of the closest stored state.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "idl/status.h"
#include "records.pb.h"
#include "server/core/metric.h"
#include "server/core/segment_block.h"
#include "server/core/tracking.h"

namespace trajlib::core {

/// The answer of a policy query.
struct PolicyAnswer {
  std::array<double, kMaxDim> action{};  ///< the segment's, with the library's tracking applied
  uint32_t action_dim = 0;
  uint64_t segment = 0;  ///< id of the answering segment (segment_id.h)
  double distance = 0;   ///< its effective distance: metric * (1 + discount) + penalty
};

/// Discount and penalty of one segment (thesis 3.3.1, 3.4.2).
struct SegmentFactors {
  uint64_t segment = 0;
  double discount = 0;
  double penalty = 0;
};

/// Tuning of how appended trajectories are indexed.
struct PolicyLibraryOptions {
  /// Appended segments go to a small "delta" kd-tree, rebuilt on each append; when it holds
  /// more than max(min_merge, base / merge_ratio) segments it is merged into the base tree.
  size_t min_merge = 4096;
  size_t merge_ratio = 8;
};

/// One library's policy (thesis 3.1, 3.3.1): the action of the stored state closest to the
/// query under the library's metric, each segment's distance raised by its discount and
/// penalty. Of segments at the same distance the one with the larger id answers: the later
/// segment of a trajectory, so that a dog stance equal to the states before and after a step in
/// place is answered by the step after it — the library skips steps in place (thesis 3.4.3)
/// instead of repeating them. A library with tracking (records::PolicyTracking) answers with
/// the segment's action corrected towards its state.
///
/// Thread-safety: Query and the accessors may be called from any number of threads at once,
/// also while one writer calls Append or SetSegments; they take no mutex and allocate nothing.
/// (Loading the snapshot, std::atomic<std::shared_ptr>, is not lock-free in GCC 12's libstdc++:
/// it spins on a lock bit in the pointer for the few instructions of the load and the count's
/// increment, so concurrent queries share one cache line there.)
/// Writers are serialised by an internal mutex. A query sees either the library before an
/// append or after it, never part of it. SetSegments writes discounts and penalties in place,
/// segment by segment (SegmentBlock), and then publishes the new version: a query that runs
/// during it may see some of its changes and not others. Writers build new kd-trees in their own
/// thread and publish them with one atomic pointer swap, so queries keep flowing while trajectories
/// are added.
class PolicyLibrary {
 public:
  PolicyLibrary(const PolicyLibrary&) = delete;
  PolicyLibrary& operator=(const PolicyLibrary&) = delete;
  PolicyLibrary(PolicyLibrary&&) = delete;
  PolicyLibrary& operator=(PolicyLibrary&&) = delete;
  ~PolicyLibrary();

  /// Builds the policy of a stored library. kInvalidArgument for a bad metric or a trajectory
  /// whose dimensions do not match the library's.
  static StatusOr<std::unique_ptr<PolicyLibrary>> Build(const records::LibraryFile& file,
                                                        const PolicyLibraryOptions& options = {});

  /// The action for `state`. kInvalidArgument when state has the wrong dimension or a
  /// non-finite number (the message names it); kFailedPrecondition when the library is empty.
  Status Query(std::span<const double> state, PolicyAnswer* answer) const;
  /// The same answer by a linear scan over every segment (for tests and benchmarks).
  Status QueryLinear(std::span<const double> state, PolicyAnswer* answer) const;

  /// The closest segment to `state` other than `excluded` (the second-best step of thesis 3.4.2
  /// when `excluded` is the best), by a linear scan: for mutations, not for the hot path.
  /// kInvalidArgument as Query; kFailedPrecondition when the library holds no other segment.
  Status QueryExcluding(std::span<const double> state, uint64_t excluded,
                        PolicyAnswer* answer) const;
  /// The effective distance of `segment` from `state` (metric, discount and penalty applied).
  /// kInvalidArgument as Query; kNotFound when there is no such segment.
  StatusOr<double> SegmentDistance(std::span<const double> state, uint64_t segment) const;

  /// Adds stored trajectories (ids assigned by the store) and sets the library version.
  /// kInvalidArgument, and nothing added, if one does not fit the library's dimensions.
  Status Append(const std::vector<records::Trajectory>& trajectories, uint64_t version);

  /// The current factors of a segment; kNotFound if there is no such segment.
  StatusOr<SegmentFactors> GetSegment(uint64_t segment) const;
  /// Whether Append would take `t` (its id aside): dimensions, whole segments, discounts and
  /// penalties per segment, and states the metric can scale (finite, not overflowing).
  /// kInvalidArgument saying what is wrong. Lets a caller refuse a trajectory before storing it.
  /// The message names the trajectory by `label`, or when that is empty by its id.
  Status CheckTrajectory(const records::Trajectory& t, std::string_view label = {}) const;
  /// Sets factors of existing segments and the library version. kNotFound, and nothing
  /// changed, if one does not exist.
  Status SetSegments(std::span<const SegmentFactors> changes, uint64_t version);

  /// The library record (its version is the one of the last applied mutation).
  records::Library info() const;
  const std::string& name() const { return name_; }
  records::Robot robot() const { return robot_; }
  uint32_t state_dim() const { return metric_.dim(); }
  uint32_t action_dim() const { return action_dim_; }
  uint64_t version() const;
  size_t pairs() const;
  size_t trajectories() const;

 private:
  struct Snapshot {
    std::shared_ptr<SegmentBlock> base;
    std::shared_ptr<SegmentBlock> delta;
    size_t trajectories = 0;
    uint64_t version = 0;
    size_t pairs() const { return base->size() + delta->size(); }
  };
  PolicyLibrary() = default;
  Status CheckState(std::span<const double> state) const;
  /// CheckState, then the state scaled by the metric into `scaled`; kInvalidArgument when a
  /// scaled coordinate overflows (a finite state too large for the weights).
  Status ScaleState(std::span<const double> state, double* scaled) const;
  Status Search(std::span<const double> state, bool linear, PolicyAnswer* answer) const;
  /// kInvalidArgument when the tracking correction overflows (huge gains far from the segment).
  Status Answer(const Nearest& best, const double* scaled_query, PolicyAnswer* answer) const;
  Status AddColumns(const records::Trajectory& t, SegmentColumns* columns) const;
  /// Publishes `next` and retires the snapshot it replaces. Requires writer_.
  void Publish(std::shared_ptr<const Snapshot> next);

  std::string name_;
  records::Robot robot_ = records::ROBOT_UNSPECIFIED;
  records::Library info_;  // guarded by writer_ (version comes from the snapshot)
  Metric metric_;
  Tracking tracking_;  // immutable after Build
  uint32_t action_dim_ = 0;
  PolicyLibraryOptions options_;
  std::atomic<std::shared_ptr<const Snapshot>> snapshot_;
  // Replaced snapshots, kept until no query holds them, so that freeing their trees happens in
  // a writer's thread and never inside a query (guarded by writer_).
  std::vector<std::shared_ptr<const Snapshot>> retired_;
  mutable std::mutex writer_;
};

}  // namespace trajlib::core
