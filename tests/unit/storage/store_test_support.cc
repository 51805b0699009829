// Helpers of the store tests (see store_test_support.h).
#include "tests/unit/storage/store_test_support.h"

#include <sqlite3.h>

#include <pqxx/pqxx>
#include <regex>

namespace trajlib::storage::testing_support {

testing::AssertionResult HasError(const Status& status, StatusCode code, const std::string& text) {
  if (status.code() != code) {
    return testing::AssertionFailure()
           << "expected " << StatusCodeName(code) << ", got " << status.ToString();
  }
  if (status.message().find(text) == std::string::npos) {
    return testing::AssertionFailure()
           << "message '" << status.message() << "' does not contain '" << text << "'";
  }
  return testing::AssertionSuccess();
}

records::Library MazeLibrary(const std::string& name) {
  records::Library library;
  library.set_name(name);
  library.set_robot(records::ROBOT_MAZE);
  library.set_kind("trajectory");
  library.set_environment_id("maze-7x7");
  library.set_state_dim(4);
  library.set_action_dim(2);
  for (double w : {100.0, 100.0, 10.0, 10.0}) library.mutable_metric()->add_weights(w);
  library.set_description("test library");
  return library;
}

records::Trajectory MazeTrajectory(int segments, double base) {
  records::Trajectory t;
  t.set_origin(records::ORIGIN_PLANNER);
  t.set_state_dim(4);
  t.set_action_dim(2);
  for (int i = 0; i < segments * 4; ++i) t.add_states(base + 0.25 * i);
  for (int i = 0; i < segments * 2; ++i) t.add_actions(base - 0.5 * i);
  t.set_note("planner " + std::to_string(base));
  return t;
}

records::TransferBasis SmallBasis(const std::string& name) {
  records::TransferBasis b;
  b.set_name(name);
  b.set_feature_size(3);
  for (double v : {0.1, 0.2, 0.3}) b.add_mean(v);
  b.set_components(2);
  for (double v : {1.0, 0.0, 0.0, 0.0, 1.0, 0.0}) b.add_basis(v);
  for (double v : {0.7, 0.95, 1.0}) b.add_energy(v);
  b.set_training_features(10);
  b.add_terrains("rocks-1");
  return b;
}

std::vector<double> Observations(int n, double base) {
  std::vector<double> o;
  for (int i = 0; i < n * 10; ++i) o.push_back(base + 0.001 * i);
  return o;
}

records::Terrain TestTerrain(const std::string& name, uint32_t nx, uint32_t ny, float base) {
  records::Terrain t;
  t.set_name(name);
  t.set_x0(-0.1);
  t.set_y0(0.25);
  t.set_resolution(0.005);
  t.set_nx(nx);
  t.set_ny(ny);
  for (uint32_t i = 0; i < nx * ny; ++i)
    t.add_heights(base + 0.01f * static_cast<float>(i) - 0.02f);
  t.set_source("generated modular-rocks seed 3");
  t.set_description("test terrain");
  return t;
}

records::Library DogLibrary(const std::string& name, const std::string& terrain) {
  records::Library library;
  library.set_name(name);
  library.set_robot(records::ROBOT_DOG);
  library.set_kind("step");
  library.set_environment_id(terrain);
  library.set_state_dim(12);
  library.set_action_dim(12);
  return library;
}

records::MutationAnswer AnswerWithVersion(uint64_t version) {
  records::MutationAnswer a;
  a.set_version(version);
  a.add_ids(7);
  a.set_planner_status("EXACT_SOLUTION");
  return a;
}

void Fill(Store& store, const std::string& name, const std::vector<int>& segments) {
  ASSERT_TRUE(store.CreateLibrary(MazeLibrary(name)).ok());
  std::vector<records::Trajectory> ts;
  for (size_t i = 0; i < segments.size(); ++i) ts.push_back(MazeTrajectory(segments[i], i));
  if (!ts.empty()) {
    ASSERT_TRUE(store.AddTrajectories(name, &ts).ok());
  }
}

int64_t Fnv1a64(const std::string& bytes) {
  uint64_t h = 0xcbf29ce484222325u;
  for (char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3u;
  }
  return static_cast<int64_t>(h);
}

std::string Hex(const std::string& bytes) {
  constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  for (char c : bytes) {
    out += kDigits[static_cast<unsigned char>(c) >> 4];
    out += kDigits[static_cast<unsigned char>(c) & 0xf];
  }
  return out;
}

namespace {

class SqliteRaw final : public RawAccess {
 public:
  explicit SqliteRaw(const std::string& path) {
    if (sqlite3_open(path.c_str(), &db_) != SQLITE_OK) ADD_FAILURE() << sqlite3_errmsg(db_);
    sqlite3_busy_timeout(db_, 5000);
  }
  ~SqliteRaw() override { sqlite3_close(db_); }

  void Exec(const std::string& sql) override {
    char* error = nullptr;
    const int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &error);
    EXPECT_EQ(rc, SQLITE_OK) << sql << ": " << (error != nullptr ? error : "");
    sqlite3_free(error);
  }

  std::string Text(const std::string& sql) override {
    sqlite3_stmt* stmt = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr), SQLITE_OK)
        << sqlite3_errmsg(db_);
    std::string value;
    if (sqlite3_step(stmt) == SQLITE_ROW) {
      value = reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
    }
    sqlite3_finalize(stmt);
    return value;
  }

  int64_t Int(const std::string& sql) override {
    sqlite3_stmt* stmt = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr), SQLITE_OK)
        << sqlite3_errmsg(db_);
    int64_t value = -1;
    if (sqlite3_step(stmt) == SQLITE_ROW) value = sqlite3_column_int64(stmt, 0);
    sqlite3_finalize(stmt);
    return value;
  }

 private:
  sqlite3* db_ = nullptr;
};

class PostgresRaw final : public RawAccess {
 public:
  explicit PostgresRaw(const std::string& url) : conn_(url) {}

  void Exec(const std::string& sql) override {
    try {
      pqxx::nontransaction w(conn_);
      w.exec(Translate(sql));
    } catch (const std::exception& e) {
      ADD_FAILURE() << sql << ": " << e.what();
    }
  }

  std::string Text(const std::string& sql) override {
    try {
      pqxx::nontransaction w(conn_);
      const pqxx::result r = w.exec(Translate(sql));
      return r.empty() ? std::string() : r[0][0].c_str();
    } catch (const std::exception& e) {
      ADD_FAILURE() << sql << ": " << e.what();
      return {};
    }
  }

  int64_t Int(const std::string& sql) override {
    try {
      pqxx::nontransaction w(conn_);
      const pqxx::result r = w.exec(Translate(sql));
      return r.empty() ? -1 : r[0][0].as<int64_t>();
    } catch (const std::exception& e) {
      ADD_FAILURE() << sql << ": " << e.what();
      return -1;
    }
  }

 private:
  static std::string Translate(const std::string& sql) {
    static const std::regex kBlob(R"([xX]'([0-9a-fA-F]*)')");
    return std::regex_replace(sql, kBlob, "decode('$1', 'hex')");
  }

  pqxx::connection conn_;
};

}  // namespace

std::unique_ptr<RawAccess> RawSqlite(const std::string& path) {
  return std::make_unique<SqliteRaw>(path);
}

std::unique_ptr<RawAccess> RawPostgres(const std::string& url) {
  return std::make_unique<PostgresRaw>(url);
}

}  // namespace trajlib::storage::testing_support
