// Verification of every record (see sql_verify.h).
#include "storage/sql_verify.h"

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <utility>

#include "storage/checksum.h"
#include "storage/store.h"

namespace trajlib::storage {
namespace {

// One pass over every record, inside the session's read transaction.
class Verifier {
 public:
  Verifier(SqlSession& session, records::VerifyReport* report)
      : session_(session), report_(report) {}

  void Run() {
    Libraries();
    Trajectories();
    Observations();
    Terrains();
    Answers();
    TransferBases();
  }

 private:
  records::StoreDamage* Damage(const char* kind, std::string message) {
    records::StoreDamage* d = report_->add_damage();
    d->set_kind(kind);
    d->set_message(std::move(message));
    return d;
  }

  // Steps `sql` and calls `row` per row; a table that cannot be read (a damaged page) is damage
  // of the database, and the check goes on with the next table.
  template <typename Row>
  void ForEachRow(const char* sql, const char* table, Row&& row) {
    StatusOr<Query> query = session_.Prepare(sql);
    if (!query.ok()) {
      Damage("database", query.status().message());
      return;
    }
    const std::string what = std::string("reading table ") + table;
    while (true) {
      StatusOr<bool> more = query->Step(what);
      if (!more.ok()) {
        Damage("database", more.status().message());
        return;
      }
      if (!*more) return;
      row(*query);
    }
  }

  void Libraries() {
    ForEachRow("SELECT name, checksum, record FROM libraries ORDER BY name", "libraries",
               [&](const Query& s) {
                 report_->set_libraries(report_->libraries() + 1);
                 const std::string name = std::string(s.Text(0));
                 const std::string context = "library '" + name + "'";
                 const std::string_view blob = s.Blob(2);
                 std::string error;
                 records::Library library;
                 if (Checksum(blob) != s.Int(1)) {
                   error = context + ": library record checksum mismatch";
                 } else if (!library.ParseFromArray(blob.data(), static_cast<int>(blob.size())) ||
                            library.name() != name) {
                   error = context + ": library record does not parse";
                 }
                 if (!error.empty()) {
                   Damage("library", std::move(error))->set_library(name);
                   return;
                 }
                 libraries_.emplace(name, std::move(library));
               });
  }

  void Trajectories() {
    ForEachRow(
        "SELECT library, id, pairs, checksum, record FROM trajectories ORDER BY library, id",
        "trajectories", [&](const Query& s) {
          report_->set_trajectories(report_->trajectories() + 1);
          const std::string library = std::string(s.Text(0));
          const auto id = static_cast<uint64_t>(s.Int(1));
          const std::string context = "library '" + library + "' trajectory " + std::to_string(id);
          const std::string_view blob = s.Blob(4);
          std::string error;
          records::Trajectory t;
          if (Checksum(blob) != s.Int(3)) {
            error = context + ": checksum mismatch";
          } else if (!t.ParseFromArray(blob.data(), static_cast<int>(blob.size())) ||
                     t.id() != id) {
            error = context + ": does not parse";
          } else if (const auto it = libraries_.find(library); it != libraries_.end()) {
            const Status valid =
                ValidateTrajectory(t, it->second.state_dim(), it->second.action_dim());
            const uint64_t segments = t.state_dim() == 0 ? 0 : t.states_size() / t.state_dim();
            if (!valid.ok()) {
              error = context + ": stored record is invalid: " + valid.message();
            } else if (static_cast<int64_t>(segments) != s.Int(2)) {
              error = context + ": holds " + std::to_string(segments) + " pairs, its row says " +
                      std::to_string(s.Int(2));
            }
          }
          if (!error.empty()) {
            records::StoreDamage* d = Damage("trajectory", std::move(error));
            d->set_library(library);
            d->set_trajectory(id);
          }
        });
  }

  void Observations() {
    ForEachRow(
        "SELECT library, id, count, checksum, record FROM observations ORDER BY library, id",
        "observations", [&](const Query& s) {
          report_->set_observation_batches(report_->observation_batches() + 1);
          const std::string library = std::string(s.Text(0));
          const auto id = static_cast<uint64_t>(s.Int(1));
          const std::string context =
              "library '" + library + "' observation batch " + std::to_string(id);
          const std::string_view blob = s.Blob(4);
          std::string error;
          records::ObservationBatch batch;
          if (Checksum(blob) != s.Int(3)) {
            error = context + ": checksum mismatch";
          } else if (!batch.ParseFromArray(blob.data(), static_cast<int>(blob.size())) ||
                     batch.width() == 0 || batch.values_size() % batch.width() != 0 ||
                     static_cast<int64_t>(batch.values_size() / batch.width()) != s.Int(2)) {
            error = context + ": does not parse";
          } else if (const auto it = libraries_.find(library);
                     it != libraries_.end() && ObservationWidth(it->second) != batch.width()) {
            error = context + ": observations of " + std::to_string(batch.width()) +
                    " numbers, the library's have " + std::to_string(ObservationWidth(it->second));
          }
          if (!error.empty()) {
            records::StoreDamage* d = Damage("observations", std::move(error));
            d->set_library(library);
            d->set_trajectory(id);
          }
        });
  }

  void Terrains() {
    ForEachRow(
        "SELECT name, checksum, summary_checksum, summary, record FROM terrains ORDER BY name",
        "terrains", [&](const Query& s) {
          report_->set_terrains(report_->terrains() + 1);
          const std::string name = std::string(s.Text(0));
          const std::string context = "terrain '" + name + "'";
          const std::string_view summary = s.Blob(3);
          const std::string_view blob = s.Blob(4);
          std::string error;
          records::TerrainSummary parsed_summary;
          records::Terrain terrain;
          if (Checksum(summary) != s.Int(2)) {
            error = context + ": summary checksum mismatch";
          } else if (!parsed_summary.ParseFromArray(summary.data(),
                                                    static_cast<int>(summary.size())) ||
                     parsed_summary.name() != name) {
            error = context + ": summary does not parse";
          } else if (Checksum(blob) != s.Int(1)) {
            error = context + ": checksum mismatch";
          } else if (!terrain.ParseFromArray(blob.data(), static_cast<int>(blob.size())) ||
                     terrain.name() != name) {
            error = context + ": does not parse";
          } else if (const Status valid = ValidateTerrain(terrain); !valid.ok()) {
            error = context + ": stored record is invalid: " + valid.message();
          }
          if (!error.empty()) Damage("terrain", std::move(error))->set_name(name);
        });
  }

  void Answers() {
    ForEachRow(
        "SELECT client, request, checksum, record FROM answers", "answers", [&](const Query& s) {
          report_->set_answers(report_->answers() + 1);
          const std::string_view blob = s.Blob(3);
          records::MutationAnswer answer;
          if (Checksum(blob) != s.Int(2) ||
              !answer.ParseFromArray(blob.data(), static_cast<int>(blob.size()))) {
            Damage("answer", "the recorded answer to request " +
                                 std::to_string(static_cast<uint64_t>(s.Int(1))) + " of client " +
                                 std::to_string(static_cast<uint64_t>(s.Int(0))) + " is damaged");
          }
        });
  }

  void TransferBases() {
    ForEachRow("SELECT name, checksum, record FROM transfer_bases ORDER BY name", "transfer_bases",
               [&](const Query& s) {
                 report_->set_transfer_bases(report_->transfer_bases() + 1);
                 const std::string name = std::string(s.Text(0));
                 const std::string context = "transfer basis '" + name + "'";
                 const std::string_view blob = s.Blob(2);
                 std::string error;
                 records::TransferBasis basis;
                 if (Checksum(blob) != s.Int(1)) {
                   error = context + ": checksum mismatch";
                 } else if (!basis.ParseFromArray(blob.data(), static_cast<int>(blob.size())) ||
                            basis.name() != name) {
                   error = context + ": does not parse";
                 } else if (const Status valid = ValidateTransferBasis(basis); !valid.ok()) {
                   error = context + ": stored record is invalid: " + valid.message();
                 }
                 if (!error.empty()) Damage("transfer_basis", std::move(error))->set_name(name);
               });
  }

  SqlSession& session_;
  records::VerifyReport* report_;
  std::map<std::string, records::Library> libraries_;  // the readable ones, by name
};

}  // namespace

void VerifyRecords(SqlSession& session, records::VerifyReport* report) {
  Verifier(session, report).Run();
}

}  // namespace trajlib::storage
