// What the store tests share: records to store, error matchers, the checksum the store
// documents, and raw access to a store's database behind its back (to damage or inspect it).
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "idl/status.h"
#include "records.pb.h"
#include "storage/store.h"

namespace trajlib::storage::testing_support {

testing::AssertionResult HasError(const Status& status, StatusCode code, const std::string& text);

records::Library MazeLibrary(const std::string& name);

/// Values depend on `base` so that trajectories are told apart after a round trip.
records::Trajectory MazeTrajectory(int segments, double base = 0);

/// A transfer basis of 3-sample features with 2 components.
records::TransferBasis SmallBasis(const std::string& name);

/// `n` maze transitions (10 numbers each), told apart by `base`.
std::vector<double> Observations(int n, double base = 0);

/// A small terrain whose heights depend on `base`, so that terrains are told apart.
records::Terrain TestTerrain(const std::string& name, uint32_t nx = 6, uint32_t ny = 4,
                             float base = 0);

/// A dog step library planned on `terrain`.
records::Library DogLibrary(const std::string& name, const std::string& terrain);

/// A journaled mutation's answer carrying `version`.
records::MutationAnswer AnswerWithVersion(uint64_t version);

/// Creates library `name` in `store` holding trajectories of the given segment counts.
void Fill(Store& store, const std::string& name, const std::vector<int>& segments);

/// The checksum the store documents: 64-bit FNV-1a, as a signed integer.
int64_t Fnv1a64(const std::string& bytes);

/// Lower-case hex of `bytes`, for blob literals (x'...').
std::string Hex(const std::string& bytes);

/// SQL on a store's database, on a connection of its own. Blob literals are written x'hex'
/// (SQLite's form; the PostgreSQL one translates them). A failing statement fails the test.
class RawAccess {
 public:
  virtual ~RawAccess() = default;
  virtual void Exec(const std::string& sql) = 0;
  /// The first column of the first row; -1 when there is none.
  virtual int64_t Int(const std::string& sql) = 0;
  /// The first column of the first row as text; empty when there is none.
  virtual std::string Text(const std::string& sql) = 0;
};

std::unique_ptr<RawAccess> RawSqlite(const std::string& path);
/// `url` is what the store was opened with (its search_path is the test's schema).
std::unique_ptr<RawAccess> RawPostgres(const std::string& url);

}  // namespace trajlib::storage::testing_support
