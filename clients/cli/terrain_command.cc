// `trajlib terrain generate` (see terrain_command.h).
#include "clients/cli/terrain_command.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>

#include "drivers/dog/point_cloud_io.h"
#include "drivers/dog/terrain_generators.h"

namespace trajlib::cli {

StatusOr<TerrainGenerateResult> RunTerrainGenerate(const TerrainGenerateArgs& args) {
  TRAJLIB_ASSIGN_OR_RETURN(const dog::TerrainKind kind, dog::ParseTerrainKind(args.kind));
  const std::string& out = args.output;
  if (out.size() < 5 || out.compare(out.size() - 4, 4, ".pcd") != 0) {
    std::string m("-o: '");
    m.append(out).append("' does not end in .pcd");
    return Status::InvalidArgument(std::move(m));
  }
  TerrainGenerateResult r;
  if (args.seed.has_value()) {
    r.seed = *args.seed;
  } else {
    std::random_device rd;
    r.seed = (static_cast<uint64_t>(rd()) << 32) ^ rd();
  }
  dog::TerrainOptions options;
  options.boards = args.boards;
  options.resolution = args.resolution;
  TRAJLIB_ASSIGN_OR_RETURN(const dog::Heightmap boards,
                           dog::GenerateTerrain(kind, r.seed, options));
  TRAJLIB_ASSIGN_OR_RETURN(const dog::Heightmap map, dog::AppendRunout(boards, args.runout));
  TRAJLIB_RETURN_IF_ERROR(dog::SaveHeightmapPcd(map, out));
  r.size_x = map.size_x();
  r.size_y = map.size_y();
  r.nx = map.nx();
  r.ny = map.ny();
  r.min_height = map.MinHeight();
  r.max_height = map.MaxHeight();
  char line[256];
  std::snprintf(line, sizeof line,
                "%s: %d boards, %.3f x %.3f m, %d x %d nodes at %.4f m, heights %.4f .. %.4f m",
                args.kind.c_str(), args.boards, r.size_x, r.size_y, r.nx, r.ny, map.resolution(),
                r.min_height, r.max_height);
  r.summary.assign(line).append(" -> ").append(out);
  return r;
}

CLI::App* AddTerrainCommand(CLI::App& app, TerrainGenerateArgs* args) {
  CLI::App* terrain = app.add_subcommand("terrain", "LittleDog terrains (no server needed)");
  terrain->require_subcommand(1);
  CLI::App* gen = terrain->add_subcommand(
      "generate", "write a seeded terrain course (boards of 0.6 x 0.6 m along +x) as PCD");
  gen->add_option("--kind", args->kind, "terrain kind")
      ->required()
      ->check(
          CLI::IsMember({"flat", "modular-rocks", "truncated-rocks", "slopes", "gap", "barrier"}));
  gen->add_option("--boards", args->boards, "boards along +x (1..8)")->capture_default_str();
  gen->add_option("--seed", args->seed, "random seed (default: drawn and printed)");
  gen->add_option("--resolution", args->resolution, "grid spacing in m")->capture_default_str();
  gen->add_option("--runout", args->runout,
                  "m of flat ground after the last board, so that a goal beyond it has room")
      ->capture_default_str();
  gen->add_option("-o,--output", args->output, "PCD file to write")->required();
  return terrain;
}

int RunTerrainCommand(const TerrainGenerateArgs& args, bool as_json) {
  auto r = RunTerrainGenerate(args);
  if (!r.ok()) {
    std::fprintf(stderr, "trajlib: %s\n", r.status().ToString().c_str());
    return 1;
  }
  if (as_json) {
    std::cout << nlohmann::json{{"seed", r->seed},
                                {"kind", args.kind},
                                {"boards", args.boards},
                                {"size_m", {r->size_x, r->size_y}},
                                {"nodes", {r->nx, r->ny}},
                                {"resolution_m", args.resolution},
                                {"height_range_m", {r->min_height, r->max_height}},
                                {"file", args.output}}
                     .dump()
              << "\n";
  } else {
    std::cout << "seed " << r->seed << "\n" << r->summary << "\n";
  }
  return 0;
}

}  // namespace trajlib::cli
