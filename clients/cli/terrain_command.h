// `trajlib terrain generate|import|ls|rm`: LittleDog terrains, generated as PCD files without a
// server, or in the server's store.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "clients/cli/command.h"
#include "idl/status.h"
#include "records.pb.h"

namespace trajlib::cli {

/// The arguments of `trajlib terrain generate` (and of the other terrain subcommands).
struct TerrainGenerateArgs {
  std::string kind;              ///< flat|modular-rocks|truncated-rocks|slopes|gap|barrier
  int boards = 3;                ///< boards along +x
  std::optional<uint64_t> seed;  ///< drawn from std::random_device (and printed) when absent
  double resolution = 0.005;     ///< m
  double runout = 0;             ///< m of flat ground appended after the last board
  std::string output;            ///< the .pcd file to write
  /// --replace-after X: the course's part from x = X m on (run-out included) is replaced by new
  /// ground of `replace_kind` (default: `kind`) drawn with `replace_seed`
  /// (dog::ReplaceWithNewTerrain), its seam a ramp of `seam` m (0: sharp).
  std::optional<double> replace_after;
  std::optional<uint64_t> replace_seed;
  std::string replace_kind;
  double seam = 0;
  // `terrain import FILE --name NAME [--replace] [--resolution R]`, `terrain ls`,
  // `terrain rm NAME`: terrains in the server's store.
  std::string file;
  std::string name;
  bool replace = false;
  CLI::App* generate_cmd = nullptr;  ///< set by TerrainCommand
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

/// Generates the terrain (and, with replace_after, replaces its last part) and writes it. Needs
/// no server. kInvalidArgument for a bad kind, board count or resolution, an output name not
/// ending in .pcd, replace_after without replace_seed or the reverse; the errors of
/// dog::GenerateTerrain, dog::ReplaceWithNewTerrain and dog::SaveHeightmapPcd otherwise.
StatusOr<TerrainGenerateResult> RunTerrainGenerate(const TerrainGenerateArgs& args);

/// Adds `terrain` with its subcommands to `app`. `terrain generate` runs without the server and
/// prints "seed K (given)", or for a drawn seed "seed K (drawn; --seed K repeats it)", and the
/// summary line (one JSON document with --json). `terrain import FILE
/// --name NAME [--replace] [--resolution R]` reads and rasterises the point cloud here, at R,
/// before sending it (a bad file never reaches the server); `terrain ls` prints the terrain
/// table; `terrain rm NAME` deletes a terrain. Errors: RunTerrainGenerate's, the point cloud's,
/// the server's.
Command TerrainCommand(CLI::App& app);

/// Prints the terrain table of `trajlib ls` / `trajlib terrain ls`.
void PrintTerrains(const std::vector<records::TerrainSummary>& terrains);

}  // namespace trajlib::cli
