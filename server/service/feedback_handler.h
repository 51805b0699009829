// The feedback service (trajlib/feedback): how a trial ended (discounts, thesis 3.3.1), the
// transitions it observed (model update, 3.3.2) and steps chosen too often (penalties, 3.4.2).
#pragma once

#include <cstdint>

#include "idl/dds/services.h"
#include "idl/status.h"
#include "server/core/policy_library.h"
#include "server/service/dispatch.h"
#include "server/service/libraries.h"

namespace trajlib::service {

struct FeedbackOptions {
  /// Discount added to each segment a failed or stalled trial used, when the request gives 0.
  /// The distance of a segment is multiplied by (1 + discount), so 0.5 makes a segment that led
  /// to one failure count as 1.5 times as far.
  double default_discount_step = 0.5;
  /// Observed transitions kept per library at most (10 doubles each for the maze: 80 MB at the
  /// default); feedback that would exceed it is refused with kResourceExhausted.
  uint64_t max_observations = 1000000;
  /// A repeated step's penalty is raised to this much (m of summed foot distance) beyond what
  /// makes the second-best step win from the same stance (thesis 3.4.2).
  double repeat_penalty_margin = 0.001;
};

/// Applies trial feedback to a library: the discounts of the segments a failed or stalled
/// trial used (each distinct segment once) and its observed transitions, stored in one
/// transaction and then applied in memory (LibraryState); with OutcomeRepeated, the penalty
/// that makes the second-best segment answer from the given state. A request whose outcome,
/// step, observations (whole finite transitions) or segments are wrong changes nothing.
///
/// Thread-safety: Handle may run concurrently with every other handler.
class FeedbackHandler {
 public:
  using Service = dds::FeedbackService;
  static constexpr Dispatch kDispatch = Dispatch::kWorker;

  FeedbackHandler(LibraryState* libraries, const FeedbackOptions& options)
      : libraries_(libraries), options_(options) {}
  FeedbackHandler(const FeedbackHandler&) = delete;
  FeedbackHandler& operator=(const FeedbackHandler&) = delete;

  void Handle(const trajlib_FeedbackRequest& req, trajlib_FeedbackReply* rep);

 private:
  Status Feedback(const trajlib_FeedbackRequest& req, trajlib_FeedbackReply* rep);
  /// Feedback with OutcomeRepeated: the penalty that makes the second-best segment win.
  Status PenalizeRepeated(core::PolicyLibrary* lib, const trajlib_FeedbackRequest& req,
                          trajlib_FeedbackReply* rep);
  storage::Store& store() const { return libraries_->store(); }

  LibraryState* libraries_;
  FeedbackOptions options_;
};

}  // namespace trajlib::service
