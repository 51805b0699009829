// `trajlib terrain generate`: writes a generated LittleDog terrain course as a PCD file.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "idl/status.h"
#include "records.pb.h"

namespace CLI {
class App;
}  // namespace CLI

namespace trajlib::client {
class Client;
}  // namespace trajlib::client

namespace trajlib::cli {

/// The arguments of `trajlib terrain generate` (and of the other terrain subcommands).
struct TerrainGenerateArgs {
  std::string kind;              ///< flat|modular-rocks|truncated-rocks|slopes|gap|barrier
  int boards = 3;                ///< boards along +x
  std::optional<uint64_t> seed;  ///< drawn from std::random_device (and printed) when absent
  double resolution = 0.005;     ///< m
  double runout = 0;             ///< m of flat ground appended after the last board
  std::string output;            ///< the .pcd file to write
  // `terrain import FILE --name NAME [--replace] [--resolution R]`, `terrain ls`,
  // `terrain rm NAME`: terrains in the server's store.
  std::string file;
  std::string name;
  bool replace = false;
  CLI::App* generate_cmd = nullptr;  ///< set by AddTerrainCommand
  CLI::App* import_cmd = nullptr;
  CLI::App* ls_cmd = nullptr;
  CLI::App* rm_cmd = nullptr;
};

/// What a run produced, for printing.
struct TerrainGenerateResult {
  uint64_t seed = 0;
  std::string summary;  ///< one line: kind, boards, size, nodes, height range, file
  double size_x = 0, size_y = 0, min_height = 0, max_height = 0;
  int nx = 0, ny = 0;
};

/// Generates the terrain and writes it. Needs no server. kInvalidArgument for a bad kind,
/// board count or resolution, or an output name not ending in .pcd; the errors of
/// dog::GenerateTerrain and dog::SaveHeightmapPcd otherwise.
StatusOr<TerrainGenerateResult> RunTerrainGenerate(const TerrainGenerateArgs& args);

/// Adds the `terrain` subcommand (with its `generate` subcommand) to `app`, filling `args`;
/// returns the `terrain` subcommand so the caller can test whether it was chosen.
CLI::App* AddTerrainCommand(CLI::App& app, TerrainGenerateArgs* args);

/// Runs `terrain generate`: prints "seed K" and the summary line on stdout (or one JSON document
/// with `as_json`), errors as one line on stderr. Returns the exit status.
int RunTerrainCommand(const TerrainGenerateArgs& args, bool as_json);

/// True when the chosen terrain subcommand needs the server (import, ls, rm).
bool TerrainCommandNeedsServer(const TerrainGenerateArgs& args);

/// Runs `terrain import` (the point cloud is read and rasterised here, at args.resolution; a bad
/// file never reaches the server), `terrain ls` or `terrain rm` against `client`. Returns the
/// exit status; errors as one line on stderr.
int RunTerrainServerCommand(const TerrainGenerateArgs& args, client::Client& client, bool as_json);

/// Prints the terrain table of `trajlib ls` / `trajlib terrain ls`.
void PrintTerrains(const std::vector<records::TerrainSummary>& terrains);

}  // namespace trajlib::cli
