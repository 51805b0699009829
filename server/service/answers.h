// Mutation replies as the store's request journal keeps them (records::MutationAnswer), and back:
// what lets a restarted server answer a retried mutation request instead of applying it again.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "idl/dds/entity.h"
#include "idl/dds/services.h"
#include "idl/status.h"
#include "records.pb.h"
#include "storage/store.h"

namespace trajlib::service {

/// The reply's fields other than client_id, request_id, status and error.
records::MutationAnswer ToAnswer(const trajlib_LibraryReply& reply);
records::MutationAnswer ToAnswer(const trajlib_AddTrajectoriesReply& reply);
records::MutationAnswer ToAnswer(const trajlib_GrowReply& reply);
records::MutationAnswer ToAnswer(const trajlib_FeedbackReply& reply);
records::MutationAnswer ToAnswer(const trajlib_TerrainReply& reply);
records::MutationAnswer ToAnswer(const trajlib_FootstepReply& reply);
records::MutationAnswer ToAnswer(const trajlib_TransferReply& reply);

/// Sets the reply's fields from `answer` (those ToAnswer keeps; a string the wire bounds is
/// cut to its bound); client_id, request_id, status and error are left as they are.
void FromAnswer(const records::MutationAnswer& answer, trajlib_LibraryReply* reply);
void FromAnswer(const records::MutationAnswer& answer, trajlib_AddTrajectoriesReply* reply);
void FromAnswer(const records::MutationAnswer& answer, trajlib_GrowReply* reply);
void FromAnswer(const records::MutationAnswer& answer, trajlib_FeedbackReply* reply);
void FromAnswer(const records::MutationAnswer& answer, trajlib_TerrainReply* reply);
void FromAnswer(const records::MutationAnswer& answer, trajlib_FootstepReply* reply);
void FromAnswer(const records::MutationAnswer& answer, trajlib_TransferReply* reply);

/// Empties the fields ToAnswer keeps (numbers 0, strings and sequences empty; sequence buffers
/// keep their capacity): a reply's state before a handler fills it, and after it fails.
void ClearReply(trajlib_LibraryReply* reply);
void ClearReply(trajlib_AddTrajectoriesReply* reply);
void ClearReply(trajlib_GrowReply* reply);
void ClearReply(trajlib_FeedbackReply* reply);
void ClearReply(trajlib_TransferReply* reply);

/// Logs that request `request` of `client` on `topic` was answered from the journal.
void LogReplay(const char* topic, uint64_t client, uint64_t request);

/// A mutation request of service S (see idl/dds/services.h) that `store`'s journal has
/// answered: a retry of a request that was applied before the server restarted (within the
/// journal's kAnswerRetentionMs). Sets `*reply` from the recorded answer with status ok, logs
/// it and returns true; when the journal cannot be read, sets the error and returns true too
/// (answering an error applies nothing, applying could apply twice). False when the request is
/// not a mutation or was never applied.
template <typename S>
bool ReplayAnswer(storage::Store& store, const typename S::Request& request,
                  typename S::Reply* reply) {
  if (!S::IsMutation(request)) return false;
  StatusOr<std::optional<records::MutationAnswer>> found =
      store.FindAnswer({request.client_id, request.request_id});
  Status status = found.status();
  if (found.ok()) {
    if (!found->has_value()) return false;
    FromAnswer(**found, reply);
    LogReplay(S::kRequestTopic, request.client_id, request.request_id);
  } else {
    status = status.WithContext("cannot tell whether this request was applied before");
  }
  reply->status = static_cast<int32_t>(status.code());
  dds::CopyString(reply->error, status.message());
  return true;
}

}  // namespace trajlib::service
