// The feedback service.
#include "server/service/feedback_handler.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <memory>
#include <span>
#include <string>
#include <unordered_set>
#include <vector>

#include "idl/dds/entity.h"
#include "idl/dds/rpc_server.h"
#include "idl/segment_id.h"
#include "server/service/answers.h"

namespace trajlib::service {
namespace {

using dds::SetReplyStatus;
using dds::ViewString;

}  // namespace

void FeedbackHandler::Handle(const trajlib_FeedbackRequest& req, trajlib_FeedbackReply* rep) {
  ClearReply(rep);
  if (ReplayAnswer<Service>(store(), req, rep)) return;
  const Status st = Feedback(req, rep);
  if (!st.ok()) {
    ClearReply(rep);
    spdlog::warn("feedback on '{}': {}", ViewString(req.library), st.ToString());
  }
  SetReplyStatus(rep, st);
}

Status FeedbackHandler::Feedback(const trajlib_FeedbackRequest& req, trajlib_FeedbackReply* rep) {
  TRAJLIB_ASSIGN_OR_RETURN(auto lib, libraries_->Loaded(ViewString(req.library)));
  if (req.outcome == trajlib_OutcomeRepeated) return PenalizeRepeated(lib.get(), req, rep);
  if (req.outcome != trajlib_OutcomeSuccess && req.outcome != trajlib_OutcomeFailure &&
      req.outcome != trajlib_OutcomeStall) {
    return Status::InvalidArgument("outcome " + std::to_string(req.outcome) +
                                   " is not success (0), failure (1), stall (2) or repeated (3)");
  }
  if (!std::isfinite(req.discount_step) || req.discount_step < 0 || req.discount_step > 1e6) {
    return Status::InvalidArgument("discount_step must be finite and in 0..1e6");
  }
  const std::span<const double> observed(req.observations._buffer, req.observations._length);
  const uint32_t width = storage::ObservationWidth(lib->info());
  if (width == 0 || observed.size() % width != 0) {
    return Status::InvalidArgument("observations hold " + std::to_string(observed.size()) +
                                   " numbers; a transition of this library has " +
                                   std::to_string(width) + " (state, action, next state)");
  }
  for (size_t i = 0; i < observed.size(); ++i) {
    if (!std::isfinite(observed[i])) {
      return Status::InvalidArgument("observations[" + std::to_string(i) + "] (transition " +
                                     std::to_string(i / width) + ") is " +
                                     storage::FormatDouble(observed[i]) + "; must be finite");
    }
  }
  rep->version = lib->version();
  rep->observations = libraries_->Observations(lib->name())->size() / width;
  const bool discount = req.outcome != trajlib_OutcomeSuccess && req.segments._length > 0;
  if (!discount && observed.empty()) return Status::Ok();
  const double step = req.discount_step > 0 ? req.discount_step : options_.default_discount_step;
  std::lock_guard<std::mutex> lock(libraries_->mutations());
  // The library as it is now: another mutation may have replaced it since it was looked up.
  TRAJLIB_ASSIGN_OR_RETURN(lib, libraries_->Loaded(lib->name()));
  const std::shared_ptr<const std::vector<double>> before = libraries_->Observations(lib->name());
  const uint64_t total = (before->size() + observed.size()) / width;
  if (total > options_.max_observations) {
    return Status::ResourceExhausted("library '" + lib->name() + "' would hold " +
                                     std::to_string(total) + " observations; at most " +
                                     std::to_string(options_.max_observations));
  }
  std::unordered_set<uint64_t> seen;
  std::vector<core::SegmentFactors> changes;
  std::vector<storage::SegmentChange> stored;
  for (uint32_t i = 0; discount && i < req.segments._length; ++i) {
    const uint64_t id = req.segments._buffer[i];
    if (!seen.insert(id).second) continue;
    TRAJLIB_ASSIGN_OR_RETURN(core::SegmentFactors f, lib->GetSegment(id));
    f.discount += step;
    changes.push_back(f);
    stored.push_back({SegmentTrajectory(id), SegmentIndex(id), f.discount, f.penalty});
  }
  uint64_t version = 0;
  TRAJLIB_RETURN_IF_ERROR(store().Journaled(
      {req.client_id, req.request_id}, [&]() -> StatusOr<records::MutationAnswer> {
        TRAJLIB_ASSIGN_OR_RETURN(version, store().RecordFeedback(lib->name(), stored, observed));
        rep->version = version;
        rep->updated = static_cast<uint32_t>(changes.size());
        rep->observed = static_cast<uint32_t>(observed.size() / width);
        rep->observations = total;
        return ToAnswer(*rep);
      }));
  TRAJLIB_RETURN_IF_ERROR(lib->SetSegments(changes, version));
  if (!observed.empty()) {
    auto after = std::make_shared<std::vector<double>>();
    after->reserve(before->size() + observed.size());
    after->insert(after->end(), before->begin(), before->end());
    after->insert(after->end(), observed.begin(), observed.end());
    libraries_->SetObservations(lib->name(), std::move(after));
  }
  return Status::Ok();
}

// ---- repeated steps (thesis 3.4.2) ----------------------------------------------------------

Status FeedbackHandler::PenalizeRepeated(core::PolicyLibrary* lib,
                                         const trajlib_FeedbackRequest& req,
                                         trajlib_FeedbackReply* rep) {
  if (req.segments._length != 1) {
    return Status::InvalidArgument("a repeated-step feedback names exactly one segment, not " +
                                   std::to_string(req.segments._length));
  }
  if (req.observations._length != 0) {
    return Status::InvalidArgument("a repeated-step feedback carries no observations");
  }
  const uint64_t segment = req.segments._buffer[0];
  const std::span<const double> state(req.state._buffer, req.state._length);
  std::lock_guard<std::mutex> lock(libraries_->mutations());
  // The library as it is now: another mutation may have replaced it since it was looked up.
  TRAJLIB_ASSIGN_OR_RETURN(const std::shared_ptr<core::PolicyLibrary> current,
                           libraries_->Loaded(lib->name()));
  lib = current.get();
  TRAJLIB_ASSIGN_OR_RETURN(core::SegmentFactors factors, lib->GetSegment(segment));
  TRAJLIB_ASSIGN_OR_RETURN(double distance, lib->SegmentDistance(state, segment));
  core::PolicyAnswer second;
  TRAJLIB_RETURN_IF_ERROR(lib->QueryExcluding(state, segment, &second));
  factors.penalty += std::max(0.0, second.distance - distance) + options_.repeat_penalty_margin;
  const std::vector<storage::SegmentChange> stored = {
      {SegmentTrajectory(segment), SegmentIndex(segment), factors.discount, factors.penalty}};
  uint64_t version = 0;
  TRAJLIB_RETURN_IF_ERROR(store().Journaled(
      {req.client_id, req.request_id}, [&]() -> StatusOr<records::MutationAnswer> {
        TRAJLIB_ASSIGN_OR_RETURN(version, store().RecordFeedback(lib->name(), stored, {}));
        rep->version = version;
        rep->updated = 1;
        rep->penalty = factors.penalty;
        return ToAnswer(*rep);
      }));
  TRAJLIB_RETURN_IF_ERROR(lib->SetSegments(std::span(&factors, 1), version));
  spdlog::info("step {} of '{}' chosen too often: penalty {:.4f} (second best {} at {:.4f})",
               segment, lib->name(), factors.penalty, second.segment, second.distance);
  return Status::Ok();
}

}  // namespace trajlib::service
