// Kill -9 of the server while mutations stream in, round after round on one store: after each
// kill the store file is checked offline (PRAGMA integrity_check, every record's checksum), the
// server restarted, and the store's contents compared with what the server acknowledged.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "idl/status.h"
#include "tests/experiments/faults/server_child.h"

namespace trajlib::faults {

/// What streams in when the server is killed.
enum class MutationKind {
  kAdd,     ///< AddTrajectories: one 200-pair trajectory per call into one library
  kImport,  ///< ImportLibrary: a new 10-trajectory, 3000-pair library per call (deleted after
            ///< its round, so that every restart loads a store of the same size)
  kGrow,    ///< Grow: an initial growth (2 plans, A*, brio-8-holes) per call, into one library
};
const char* KindName(MutationKind kind);
StatusOr<MutationKind> ParseKind(const std::string& name);

/// One round: mutations of one kind, the kill, the check, the restart, the comparison.
struct KillRound {
  MutationKind kind = MutationKind::kAdd;
  int round = 0;              ///< 1-based within its kind
  uint64_t acknowledged = 0;  ///< mutations the server acknowledged in the round
  uint64_t unresolved = 0;    ///< calls that ended without an answer (applied or not: 0..1)
  double killed_after_s = 0;  ///< from the round's start to the SIGKILL
  bool integrity_ok = false;  ///< PRAGMA integrity_check of the killed store
  uint64_t damaged = 0;       ///< records with a bad checksum after the kill
  double restart_s = 0;       ///< from the new server's spawn to its first answer
  uint64_t lost = 0;          ///< acknowledged mutations missing after the restart
  uint64_t duplicated = 0;    ///< mutations found applied more often than sent
  uint64_t half_applied = 0;  ///< libraries or trajectories found incomplete
  std::string note;           ///< what went wrong, empty when nothing did
  bool ok() const { return integrity_ok && damaged == 0 && lost + duplicated + half_applied == 0; }
};

struct KillOptions {
  int rounds = 100;  ///< per kind
  std::vector<MutationKind> kinds = {MutationKind::kAdd, MutationKind::kImport,
                                     MutationKind::kGrow};
  uint64_t seed = 1;
  /// The kill comes uniformly in [min, max] s after the round's first acknowledgement.
  double min_delay_s = 0.02;
  double max_delay_s = 0.4;
  /// A maze board (JSON) for the growth rounds.
  std::string board_json;
  /// Told after each round (progress).
  std::function<void(const KillRound&)> on_round;
};

/// Runs the rounds on `server` (started by the caller, on a fresh store), kind after kind.
/// An error only when the experiment itself cannot go on (the server does not come back);
/// what the rounds found is in the rounds.
StatusOr<std::vector<KillRound>> RunKillRounds(ServerChild& server, const KillOptions& options);

}  // namespace trajlib::faults
