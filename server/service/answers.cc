// Mutation replies to and from the request journal's records::MutationAnswer.
#include "server/service/answers.h"

#include <spdlog/spdlog.h>

#include <cstdint>
#include <string>

#include "idl/dds/entity.h"

namespace trajlib::service {
namespace {

using dds::AssignSequence;
using dds::CopyString;
using dds::ViewString;

template <typename Seq>
std::string Bytes(const Seq& seq) {
  return std::string(reinterpret_cast<const char*>(seq._buffer), seq._length);
}

template <typename Seq>
void SetBytes(const std::string& bytes, Seq* seq) {
  AssignSequence(*seq, reinterpret_cast<const uint8_t*>(bytes.data()),
                 static_cast<uint32_t>(bytes.size()));
}

}  // namespace

records::MutationAnswer ToAnswer(const trajlib_LibraryReply& reply) {
  records::MutationAnswer a;
  a.set_version(reply.version);
  a.set_payload(Bytes(reply.payload));
  return a;
}

void FromAnswer(const records::MutationAnswer& a, trajlib_LibraryReply* reply) {
  reply->version = a.version();
  SetBytes(a.payload(), &reply->payload);
}

records::MutationAnswer ToAnswer(const trajlib_AddTrajectoriesReply& reply) {
  records::MutationAnswer a;
  a.set_version(reply.version);
  a.mutable_ids()->Add(reply.ids._buffer, reply.ids._buffer + reply.ids._length);
  return a;
}

void FromAnswer(const records::MutationAnswer& a, trajlib_AddTrajectoriesReply* reply) {
  reply->version = a.version();
  AssignSequence(reply->ids, a.ids().data(), static_cast<uint32_t>(a.ids_size()));
}

records::MutationAnswer ToAnswer(const trajlib_GrowReply& reply) {
  records::MutationAnswer a;
  a.set_version(reply.version);
  a.set_added(reply.added);
  a.set_tried(reply.tried);
  a.set_planner_status(std::string(ViewString(reply.planner_status)));
  a.set_pairs(reply.pairs);
  a.set_planning_s(reply.planning_s);
  a.set_model_observations(reply.model_observations);
  a.set_model_steps(reply.model_steps);
  return a;
}

void FromAnswer(const records::MutationAnswer& a, trajlib_GrowReply* reply) {
  reply->version = a.version();
  reply->added = a.added();
  reply->tried = a.tried();
  CopyString(reply->planner_status, a.planner_status());
  reply->pairs = a.pairs();
  reply->planning_s = a.planning_s();
  reply->model_observations = a.model_observations();
  reply->model_steps = a.model_steps();
}

records::MutationAnswer ToAnswer(const trajlib_FeedbackReply& reply) {
  records::MutationAnswer a;
  a.set_version(reply.version);
  a.set_updated(reply.updated);
  a.set_observed(reply.observed);
  a.set_observations(reply.observations);
  a.set_penalty(reply.penalty);
  return a;
}

void FromAnswer(const records::MutationAnswer& a, trajlib_FeedbackReply* reply) {
  reply->version = a.version();
  reply->updated = a.updated();
  reply->observed = a.observed();
  reply->observations = a.observations();
  reply->penalty = a.penalty();
}

records::MutationAnswer ToAnswer(const trajlib_TerrainReply& reply) {
  records::MutationAnswer a;
  a.set_payload(Bytes(reply.payload));
  return a;
}

void FromAnswer(const records::MutationAnswer& a, trajlib_TerrainReply* reply) {
  SetBytes(a.payload(), &reply->payload);
}

records::MutationAnswer ToAnswer(const trajlib_FootstepReply& reply) {
  records::MutationAnswer a;
  a.set_planner_status(std::string(ViewString(reply.planner_status)));
  a.set_message(std::string(ViewString(reply.message)));
  a.mutable_steps()->Add(reply.steps._buffer, reply.steps._buffer + reply.steps._length);
  a.set_trajectory(reply.trajectory);
  a.set_version(reply.version);
  a.set_planning_s(reply.planning_s);
  a.set_cost(reply.cost);
  a.set_epsilon(reply.epsilon);
  a.set_goal_distance(reply.goal_distance);
  a.set_expansions(reply.expansions);
  return a;
}

void FromAnswer(const records::MutationAnswer& a, trajlib_FootstepReply* reply) {
  CopyString(reply->planner_status, a.planner_status());
  CopyString(reply->message, a.message());
  AssignSequence(reply->steps, a.steps().data(), static_cast<uint32_t>(a.steps_size()));
  reply->trajectory = a.trajectory();
  reply->version = a.version();
  reply->planning_s = a.planning_s();
  reply->cost = a.cost();
  reply->epsilon = a.epsilon();
  reply->goal_distance = a.goal_distance();
  reply->expansions = a.expansions();
}

records::MutationAnswer ToAnswer(const trajlib_TransferReply& reply) {
  records::MutationAnswer a;
  a.set_version(reply.version);
  a.set_payload(Bytes(reply.payload));
  return a;
}

void FromAnswer(const records::MutationAnswer& a, trajlib_TransferReply* reply) {
  reply->version = a.version();
  SetBytes(a.payload(), &reply->payload);
}

void LogReplay(const char* topic, uint64_t client, uint64_t request) {
  spdlog::info("{}: request {} of client {:016x} answered from the journal", topic, request,
               client);
}

void ClearReply(trajlib_LibraryReply* reply) { FromAnswer(records::MutationAnswer(), reply); }
void ClearReply(trajlib_AddTrajectoriesReply* reply) {
  FromAnswer(records::MutationAnswer(), reply);
}
void ClearReply(trajlib_GrowReply* reply) { FromAnswer(records::MutationAnswer(), reply); }
void ClearReply(trajlib_FeedbackReply* reply) { FromAnswer(records::MutationAnswer(), reply); }
void ClearReply(trajlib_TransferReply* reply) { FromAnswer(records::MutationAnswer(), reply); }

}  // namespace trajlib::service
