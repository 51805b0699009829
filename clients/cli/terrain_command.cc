// `trajlib terrain generate|import|ls|rm` (see terrain_command.h).
#include "clients/cli/terrain_command.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "clients/common/client.h"
#include "clients/common/command_line.h"
#include "clients/common/json_output.h"
#include "clients/common/progress.h"
#include "drivers/dog/io/point_cloud_io.h"
#include "drivers/dog/terrain_generators.h"
#include "drivers/dog/terrain_modify.h"
#include "drivers/dog/terrain_record.h"
#include "idl/plural.h"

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
  TRAJLIB_ASSIGN_OR_RETURN(dog::Heightmap map, dog::AppendRunout(boards, args.runout));
  if (args.replace_after.has_value() != args.replace_seed.has_value()) {
    return Status::InvalidArgument("--replace-after and --replace-seed go together");
  }
  if (args.replace_after.has_value()) {
    dog::TerrainKind replace_kind = kind;
    if (!args.replace_kind.empty()) {
      TRAJLIB_ASSIGN_OR_RETURN(replace_kind, dog::ParseTerrainKind(args.replace_kind));
    }
    TRAJLIB_ASSIGN_OR_RETURN(
        map, dog::ReplaceWithNewTerrain(map, replace_kind, *args.replace_seed, *args.replace_after,
                                        args.seam, options));
  }
  TRAJLIB_RETURN_IF_ERROR(dog::SaveHeightmapPcd(map, out));
  r.size_x = map.size_x();
  r.size_y = map.size_y();
  r.nx = map.nx();
  r.ny = map.ny();
  r.min_height = map.MinHeight();
  r.max_height = map.MaxHeight();
  char line[256];
  std::snprintf(line, sizeof line,
                "%s: %s, %.3f x %.3f m, %d x %d nodes at %.4f m, heights %.4f .. %.4f m",
                args.kind.c_str(), Plural(args.boards, "board").c_str(), r.size_x, r.size_y, r.nx,
                r.ny, map.resolution(), r.min_height, r.max_height);
  r.summary.assign(line);
  if (args.replace_after.has_value()) {
    std::snprintf(
        line, sizeof line, ", replaced from x = %.3f m by %s seed %llu (%s seam)",
        *args.replace_after, (args.replace_kind.empty() ? args.kind : args.replace_kind).c_str(),
        static_cast<unsigned long long>(*args.replace_seed), args.seam > 0 ? "blended" : "sharp");
    r.summary.append(line);
  }
  r.summary.append(" -> ").append(out);
  return r;
}

void PrintTerrains(const std::vector<records::TerrainSummary>& terrains) {
  std::printf("%-32s %9s %9s %8s %17s  %s\n", "TERRAIN", "NODES", "SIZE m", "RES mm", "HEIGHTS mm",
              "SOURCE");
  for (const records::TerrainSummary& t : terrains) {
    char nodes[32], size[32], heights[40];
    std::snprintf(nodes, sizeof nodes, "%ux%u", t.nx(), t.ny());
    std::snprintf(size, sizeof size, "%.2fx%.2f", (t.nx() - 1) * t.resolution(),
                  (t.ny() - 1) * t.resolution());
    std::snprintf(heights, sizeof heights, "%.1f..%.1f", 1000 * t.min_height(),
                  1000 * t.max_height());
    std::printf("%-32s %9s %9s %8.1f %17s  %s\n", t.name().c_str(), nodes, size,
                1000 * t.resolution(), heights, t.source().c_str());
    if (!t.error().empty()) std::printf("  ^ DAMAGED: %s\n", t.error().c_str());
  }
  if (terrains.empty()) std::printf("(no terrains)\n");
}

namespace {

/// Adds `terrain` and its subcommands to `app`, filling `args`; returns `terrain`.
CLI::App* AddTerrainOptions(CLI::App& app, TerrainGenerateArgs* args) {
  CLI::App* terrain = app.add_subcommand(
      "terrain", "LittleDog terrains: generate one (no server needed), import, list, delete");
  terrain->require_subcommand(1);
  CLI::App* gen = terrain->add_subcommand(
      "generate", "write a seeded terrain course (boards of 0.6 x 0.6 m along +x) as PCD");
  gen->add_option("--kind", args->kind, "terrain kind")
      ->required()
      ->check(
          CLI::IsMember({"flat", "modular-rocks", "truncated-rocks", "slopes", "gap", "barrier"}));
  gen->add_option("--boards", args->boards, "boards along +x (1..8)")->capture_default_str();
  gen->add_option("--seed", args->seed, "random seed (default: drawn, and printed to repeat)");
  gen->add_option("--resolution", args->resolution, "grid spacing in m")->capture_default_str();
  gen->add_option("--runout", args->runout,
                  "m of flat ground after the last board, so that a goal beyond it has room")
      ->capture_default_str()
      ->check(client::FiniteNumber())
      ->check(CLI::Range(0.0, dog::kMaxRunout));
  CLI::Option* after = gen->add_option(
      "--replace-after", args->replace_after,
      "replace the course from this x (m) on, run-out included, by new ground (thesis fig 4.10; "
      "at a board joint, e.g. 0.6, no rock is cut)");
  CLI::Option* rseed =
      gen->add_option("--replace-seed", args->replace_seed, "seed of the new ground")->needs(after);
  after->needs(rseed);
  gen->add_option("--replace-kind", args->replace_kind, "kind of the new ground (default: --kind)")
      ->needs(after)
      ->check(
          CLI::IsMember({"flat", "modular-rocks", "truncated-rocks", "slopes", "gap", "barrier"}));
  gen->add_option("--seam", args->seam,
                  "m over which the seam ramps from the old ground to the new (0: sharp)")
      ->needs(after)
      ->capture_default_str();
  gen->add_option("-o,--output", args->output, "PCD file to write")->required();
  args->generate_cmd = gen;

  CLI::App* imp = terrain->add_subcommand(
      "import", "store a terrain scan (PCD or PLY point cloud) in the server's store");
  imp->add_option("FILE", args->file, "point cloud (.pcd, .ply)")->required();
  imp->add_option("--name", args->name, "terrain name")->required();
  imp->add_option("--resolution", args->resolution, "heightmap grid spacing in m")
      ->capture_default_str();
  imp->add_flag("--replace", args->replace, "replace a terrain of that name");
  args->import_cmd = imp;
  args->ls_cmd = terrain->add_subcommand("ls", "list the terrains in the server's store");
  CLI::App* rm = terrain->add_subcommand("rm", "delete a terrain no dog library uses");
  rm->add_option("NAME", args->name, "terrain")->required();
  args->rm_cmd = rm;
  return terrain;
}

Status ListTerrains(client::Client& client, bool as_json) {
  TRAJLIB_ASSIGN_OR_RETURN(const std::vector<records::TerrainSummary> list, client.ListTerrains());
  if (!as_json) {
    PrintTerrains(list);
    return Status::Ok();
  }
  nlohmann::json arr = nlohmann::json::array();
  for (const records::TerrainSummary& t : list) {
    nlohmann::json j{{"name", t.name()},
                     {"nodes", {t.nx(), t.ny()}},
                     {"origin_m", {t.x0(), t.y0()}},
                     {"resolution_m", t.resolution()},
                     {"height_range_m", {t.min_height(), t.max_height()}},
                     {"source", t.source()},
                     {"created_unix_ms", t.created_unix_ms()}};
    if (!t.error().empty()) j["error"] = t.error();
    arr.push_back(j);
  }
  client::PrintJson(arr);
  return Status::Ok();
}

Status RemoveTerrain(client::Client& client, const std::string& name, bool as_json) {
  TRAJLIB_RETURN_IF_ERROR(client.DeleteTerrain(name));
  if (as_json) {
    client::PrintJson(nlohmann::json{{"deleted", name}, {"what", "terrain"}});
  } else {
    std::printf("deleted terrain '%s'\n", name.c_str());
  }
  return Status::Ok();
}

Status ImportTerrain(client::Client& client, const TerrainGenerateArgs& args, bool as_json) {
  dog::RasterOptions raster;
  raster.resolution = args.resolution;
  client::Progress& progress = client::Progress::OnStderr();
  progress.Tick("reading " + args.file);
  StatusOr<dog::PointCloudImport> read = dog::ImportPointCloud(args.file, raster);
  progress.EndTick();
  TRAJLIB_ASSIGN_OR_RETURN(const dog::PointCloudImport imported, std::move(read));
  const records::Terrain record = dog::TerrainToRecord(imported.map, args.name, args.file);
  progress.Tick("sending terrain '" + args.name + "' to the server");
  const Status sent = client.ImportTerrain(record, args.replace);
  progress.EndTick();
  if (sent.code() == StatusCode::kAlreadyExists) {
    return Status(StatusCode::kAlreadyExists, sent.message() + "; add --replace to replace it");
  }
  TRAJLIB_RETURN_IF_ERROR(sent);
  const dog::Heightmap& m = imported.map;
  if (as_json) {
    client::PrintJson(nlohmann::json{{"name", args.name},
                                     {"nodes", {m.nx(), m.ny()}},
                                     {"resolution_m", m.resolution()},
                                     {"points", imported.points},
                                     {"filled_cells", imported.filled_cells},
                                     {"outliers", imported.outliers}});
  } else {
    std::printf(
        "stored terrain '%s': %d x %d nodes at %.4f m (%.2f x %.2f m) from %s, %s filled, %s "
        "removed\n",
        args.name.c_str(), m.nx(), m.ny(), m.resolution(), m.size_x(), m.size_y(),
        Plural(imported.points, "point").c_str(), Plural(imported.filled_cells, "cell").c_str(),
        Plural(imported.outliers, "outlier").c_str());
  }
  return Status::Ok();
}

Status GenerateTerrain(const TerrainGenerateArgs& args, bool as_json) {
  TRAJLIB_ASSIGN_OR_RETURN(const TerrainGenerateResult r, RunTerrainGenerate(args));
  if (as_json) {
    nlohmann::json j{{"seed", client::IdJson(r.seed)},
                     {"kind", args.kind},
                     {"boards", args.boards},
                     {"size_m", {r.size_x, r.size_y}},
                     {"nodes", {r.nx, r.ny}},
                     {"resolution_m", args.resolution},
                     {"height_range_m", {r.min_height, r.max_height}},
                     {"file", args.output}};
    if (args.replace_after.has_value()) {
      j["replaced"] = {{"after_m", *args.replace_after},
                       {"kind", args.replace_kind.empty() ? args.kind : args.replace_kind},
                       {"seed", client::IdJson(*args.replace_seed)},
                       {"seam_m", args.seam}};
    }
    client::PrintJson(j);
  } else {
    // A given seed is the caller's already; a drawn one is what repeats this course.
    if (args.seed.has_value()) {
      std::cout << "seed " << r.seed << " (given)\n";
    } else {
      std::cout << "seed " << r.seed << " (drawn; --seed " << r.seed << " repeats it)\n";
    }
    std::cout << r.summary << "\n";
  }
  return Status::Ok();
}

}  // namespace

Command TerrainCommand(CLI::App& app) {
  auto args = std::make_shared<TerrainGenerateArgs>();
  Command c;
  c.app = AddTerrainOptions(app, args.get());
  c.run_local = [args](bool as_json) -> std::optional<Status> {
    if (!*args->generate_cmd) return std::nullopt;  // import, ls, rm: the server's store
    return GenerateTerrain(*args, as_json);
  };
  c.run = [args](client::Client& client, bool as_json) {
    if (*args->ls_cmd) return ListTerrains(client, as_json);
    if (*args->rm_cmd) return RemoveTerrain(client, args->name, as_json);
    return ImportTerrain(client, *args, as_json);
  };
  return c;
}

}  // namespace trajlib::cli
