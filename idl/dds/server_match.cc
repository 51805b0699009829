// Which trajlib server an RpcClient talks to (see server_match.h).
#include "idl/dds/server_match.h"

#include <algorithm>
#include <cstdio>

namespace trajlib::dds {
namespace {

/// Matched endpoints one look-up reads at most: a domain has a few servers, each with a shared
/// reply writer and one route per client partition (of which a client matches its own).
constexpr size_t kMaxMatched = 64;

void AddOnce(std::vector<dds_guid_t>* guids, const dds_guid_t& g) {
  for (const dds_guid_t& h : *guids) {
    if (SameParticipant(g, h)) return;
  }
  guids->push_back(g);
}

bool Contains(const std::vector<dds_guid_t>& guids, const dds_guid_t& g) {
  return std::any_of(guids.begin(), guids.end(),
                     [&](const dds_guid_t& h) { return SameParticipant(g, h); });
}

std::string Hex(const dds_guid_t& g) {
  std::string s;
  char b[3];
  for (const uint8_t v : g.v) {
    std::snprintf(b, sizeof(b), "%02x", v);
    s += b;
  }
  return s;
}

}  // namespace

std::vector<dds_guid_t> ServerMatch::MatchedParticipants(dds_entity_t request_writer,
                                                         dds_entity_t reply_reader) const {
  std::vector<dds_guid_t> guids;
  dds_instance_handle_t handles[kMaxMatched];
  if (request_writer > 0) {
    const dds_return_t n = dds_get_matched_subscriptions(request_writer, handles, kMaxMatched);
    for (dds_return_t i = 0; i < n && i < static_cast<dds_return_t>(kMaxMatched); ++i) {
      dds_builtintopic_endpoint_t* ep =
          dds_get_matched_subscription_data(request_writer, handles[i]);
      if (ep == nullptr) continue;
      AddOnce(&guids, ep->participant_key);
      dds_builtintopic_free_endpoint(ep);
    }
  }
  const dds_return_t n = dds_get_matched_publications(reply_reader, handles, kMaxMatched);
  for (dds_return_t i = 0; i < n && i < static_cast<dds_return_t>(kMaxMatched); ++i) {
    dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reply_reader, handles[i]);
    if (ep == nullptr) continue;
    AddOnce(&guids, ep->participant_key);
    dds_builtintopic_free_endpoint(ep);
  }
  std::erase_if(guids, [this](const dds_guid_t& g) { return Gone(g); });
  return guids;
}

std::vector<dds_guid_t> ServerMatch::ServingParticipants(dds_entity_t request_writer,
                                                         dds_entity_t reply_reader) const {
  std::vector<dds_guid_t> guids = MatchedParticipants(request_writer, reply_reader);
  if (directory_ != nullptr) {
    StatusOr<std::vector<ServerInfo>> announced = directory_->Servers();
    if (announced.ok()) {
      for (const ServerInfo& s : *announced) {
        if (!s.listening) AddOnce(&guids, s.participant);
      }
    }
  }
  return guids;
}

bool ServerMatch::Gone(const dds_guid_t& participant) const {
  ServerInfo info;
  return directory_ != nullptr &&
         directory_->ByParticipant(participant, &info) == ServerDirectory::Heard::kGone;
}

bool ServerMatch::Shared(const dds_guid_t& participant) const {
  ServerInfo info;
  return directory_ != nullptr &&
         directory_->ByParticipant(participant, &info) == ServerDirectory::Heard::kAlive &&
         info.shared_store;
}

std::string ServerMatch::Name(const dds_guid_t& participant) const {
  ServerInfo info;
  if (directory_ != nullptr &&
      directory_->ByParticipant(participant, &info) != ServerDirectory::Heard::kNothing) {
    return DescribeServer(info);
  }
  return "an unannounced server (DDS participant " + Hex(participant) + ")";
}

Status ServerMatch::Conflict(const std::vector<dds_guid_t>& participants) {
  std::string names;
  for (size_t i = 0; i < participants.size(); ++i) {
    if (i > 0) names += i + 1 == participants.size() ? " and " : ", ";
    names += Name(participants[i]);
  }
  conflict_ = Status::FailedPrecondition(
      std::to_string(participants.size()) + " trajlib servers answer on " + service_ + ": " +
      names +
      "; a client talks to one: stop one or give it another --domain (servers of one shared "
      "store: --shared-store on each)");
  return conflict_;
}

void ServerMatch::WaitToHear(const std::vector<dds_guid_t>& participants) const {
  if (directory_ == nullptr || participants.empty()) return;
  const dds_time_t deadline =
      dds_time() +
      DDS_MSECS(participants.size() > 1 ? kAnnouncementWaitMs : kOwnAnnouncementWaitMs);
  for (;;) {
    bool all = true;
    ServerInfo info;
    for (const dds_guid_t& g : participants) {
      all = all && directory_->ByParticipant(g, &info) != ServerDirectory::Heard::kNothing;
    }
    const dds_time_t now = dds_time();
    if (all || now >= deadline) return;
    if (!directory_->WaitForNews(std::min(deadline, now + DDS_MSECS(20))).ok()) return;
  }
}

Status ServerMatch::Connected(dds_entity_t request_writer, dds_entity_t reply_reader) {
  if (!conflict_.ok()) return conflict_;
  request_writer_ = request_writer;
  // The announcements of the participants matched: their names, whether they share a store,
  // and those of other servers, discovered at about the same time.
  if (directory_ != nullptr) directory_->AwaitSettled(kSettleMs, kAnnouncementWaitMs);
  std::vector<dds_guid_t> parts = ServingParticipants(request_writer, reply_reader);
  WaitToHear(parts);
  parts = ServingParticipants(request_writer, reply_reader);
  if (parts.empty()) return Status::Ok();  // the server left again: the first reply decides
  const bool shared =
      std::all_of(parts.begin(), parts.end(), [this](const dds_guid_t& g) { return Shared(g); });
  if (parts.size() > 1 && !shared) return Conflict(parts);
  server_ = parts.front();
  has_server_ = true;
  return Status::Ok();
}

bool ServerMatch::FromNewWriter(dds_entity_t reply_reader, dds_instance_handle_t writer) {
  if (!conflict_.ok()) return false;
  if (std::find(accepted_.begin(), accepted_.end(), writer) != accepted_.end()) {
    last_writer_ = writer;
    return true;
  }
  dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reply_reader, writer);
  // A writer no longer matched has just left with its server: its reply stands, and the next
  // reply from a writer still there decides.
  if (ep == nullptr) return true;
  const dds_guid_t from = ep->participant_key;
  dds_builtintopic_free_endpoint(ep);
  if (!has_server_) {
    server_ = from;
    has_server_ = true;
  } else if (!SameParticipant(from, server_)) {
    std::vector<dds_guid_t> parts = MatchedParticipants(request_writer_, reply_reader);
    WaitToHear(parts);
    parts = MatchedParticipants(request_writer_, reply_reader);
    if (!Contains(parts, server_)) {
      // The server talked to has left, or is gone: a restarted server answers.
      server_ = from;
      accepted_.clear();
    } else if (!(Shared(server_) && Shared(from))) {
      (void)Conflict({server_, from});
      return false;
    }
  }
  if (accepted_.size() < kMaxAccepted) accepted_.push_back(writer);
  last_writer_ = writer;
  return true;
}

}  // namespace trajlib::dds
