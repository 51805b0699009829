// bench-kdtree: nanoflann (what server/core uses) against FLANN (what PCL's KdTreeFLANN wraps) for
// exact 1-NN on 4-D maze points: build time, query time, memory.
#include <malloc.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <flann/flann.hpp>
#include <fstream>
#include <memory>
#include <nanoflann.hpp>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "server/core/metric.h"
#include "tests/bench/bench_support.h"

namespace trajlib::bench {
namespace {

using json = nlohmann::ordered_json;

struct Options {
  std::vector<size_t> sizes = {100000, 1000000};
  size_t queries = 20000;
  uint64_t seed = 20080803;
  bool json = false;
};

/// Resident set size of this process in bytes (from /proc/self/statm).
double ResidentBytes() {
  std::ifstream f("/proc/self/statm");
  size_t pages = 0, resident = 0;
  f >> pages >> resident;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE));
}

struct Result {
  std::string library;
  size_t points = 0;
  double build_ms = 0;
  double query_ns = 0;
  double reported_mb = 0;   // what the library says its index uses
  double rss_mb = 0;        // growth of the resident set while building
  uint64_t mismatches = 0;  // answers at another distance than nanoflann's
};

/// nanoflann's view of a point array.
struct Cloud {
  const std::vector<double>* points;
  size_t kdtree_get_point_count() const { return points->size() / 4; }
  double kdtree_get_pt(size_t i, size_t d) const { return (*points)[i * 4 + d]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};

using NanoIndex = nanoflann::KDTreeSingleIndexAdaptor<
    nanoflann::L2_Simple_Adaptor<double, Cloud, double, uint32_t>, Cloud, 4, uint32_t>;

/// Scaled states (the metric's weights applied, as server/core indexes them).
std::vector<double> ScaledPoints(const records::LibraryFile& file) {
  auto metric = core::Metric::Make(file.library().metric(), 4);
  std::vector<double> out;
  for (const records::Trajectory& t : file.trajectories()) {
    for (int i = 0; i + 4 <= t.states_size(); i += 4) {
      double s[4];
      metric->Scale(t.states().data() + i, s);
      out.insert(out.end(), s, s + 4);
    }
  }
  return out;
}

std::vector<Result> RunSize(const records::LibraryFile& file, const std::vector<double>& queries) {
  const std::vector<double> points = ScaledPoints(file);
  const size_t n = points.size() / 4;
  const size_t nq = queries.size() / 4;
  std::vector<Result> out;
  std::vector<double> reference(nq);

  // ---- nanoflann, as server/core builds it (leaf size 16, double, compile-time dimension 4)
  {
    Result r{"nanoflann 1.4.3 (double)", n};
    malloc_trim(0);
    const double rss0 = ResidentBytes();
    const Cloud cloud{&points};
    auto t = Clock::now();
    auto index =
        std::make_unique<NanoIndex>(4, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    index->buildIndex();
    r.build_ms = SecondsSince(t) * 1e3;
    r.rss_mb = (ResidentBytes() - rss0) / 1e6;
    r.reported_mb = static_cast<double>(index->usedMemory(*index)) / 1e6;
    t = Clock::now();
    for (size_t q = 0; q < nq; ++q) {
      uint32_t idx = 0;
      double dist = 0;
      nanoflann::KNNResultSet<double, uint32_t> result(1);
      result.init(&idx, &dist);
      index->findNeighbors(result, &queries[q * 4], nanoflann::SearchParams());
      reference[q] = dist;
    }
    r.query_ns = SecondsSince(t) * 1e9 / static_cast<double>(nq);
    out.push_back(r);
  }

  // ---- FLANN, exact single kd-tree as PCL's KdTreeFLANN sets it up (KDTreeSingleIndexParams,
  // unlimited checks, one query at a time); in double like server/core, and in float like PCL.
  auto run_flann = [&](auto element, const char* name) {
    using T = decltype(element);
    Result r{name, n};
    std::vector<T> data(points.begin(), points.end());
    std::vector<T> qdata(queries.begin(), queries.end());
    malloc_trim(0);
    const double rss0 = ResidentBytes();
    flann::Matrix<T> dataset(data.data(), n, 4);
    auto t = Clock::now();
    flann::Index<flann::L2_Simple<T>> index(dataset, flann::KDTreeSingleIndexParams(16));
    index.buildIndex();
    r.build_ms = SecondsSince(t) * 1e3;
    r.rss_mb = (ResidentBytes() - rss0) / 1e6;
    r.reported_mb = static_cast<double>(index.usedMemory()) / 1e6;
    flann::SearchParams params(flann::FLANN_CHECKS_UNLIMITED, 0.0f, true);
    std::vector<int> idx(1);
    std::vector<T> dist(1);
    flann::Matrix<int> indices(idx.data(), 1, 1);
    flann::Matrix<T> dists(dist.data(), 1, 1);
    std::vector<double> got(nq);
    t = Clock::now();
    for (size_t q = 0; q < nq; ++q) {
      flann::Matrix<T> query(&qdata[q * 4], 1, 4);
      index.knnSearch(query, indices, dists, 1, params);
      got[q] = static_cast<double>(dist[0]);
    }
    r.query_ns = SecondsSince(t) * 1e9 / static_cast<double>(nq);
    // Squared distances; float carries about 7 digits.
    const double tolerance = sizeof(T) == 4 ? 1e-4 : 1e-9;
    for (size_t q = 0; q < nq; ++q) {
      if (std::abs(got[q] - reference[q]) > tolerance * std::max(1.0, reference[q])) {
        ++r.mismatches;
      }
    }
    out.push_back(r);
  };
  run_flann(double{}, "FLANN 1.9.2 (double)");
  run_flann(float{}, "FLANN 1.9.2 (float, as PCL)");
  return out;
}

int Run(const Options& opt) {
  FILE* out = opt.json ? stderr : stdout;
  const MachineInfo machine = Machine();
  std::fprintf(out, "bench-kdtree: seed %" PRIu64 ", %zu queries per size, exact 1-NN, 4-D\n",
               opt.seed, opt.queries);
  std::fprintf(out, "machine: %u cpus, %s, %s\n\n", machine.nproc, machine.cpu.c_str(),
               machine.kernel.c_str());
  std::mt19937_64 rng(opt.seed);
  std::vector<double> queries;
  {
    // Query states like a robot's, scaled by the maze metric (positions x100, velocities x10).
    const std::vector<MazeState> states = RandomMazeStates(rng, opt.queries);
    for (const MazeState& s : states) {
      queries.insert(queries.end(), {s.v[0] * 100, s.v[1] * 100, s.v[2] * 10, s.v[3] * 10});
    }
  }
  std::vector<Result> all;
  for (size_t k = 0; k < opt.sizes.size(); ++k) {
    std::fprintf(stderr, "%zu points...\n", opt.sizes[k]);
    const records::LibraryFile file = RandomMazeLibrary("kd", opt.sizes[k], opt.seed + 1 + k);
    for (Result& r : RunSize(file, queries)) all.push_back(r);
  }
  std::fprintf(out, "  %-28s %9s %10s %10s %12s %11s %9s\n", "library", "points", "build ms",
               "query ns", "reported MB", "RSS+ MB", "mismatch");
  for (const Result& r : all) {
    std::fprintf(out, "  %-28s %9zu %10.1f %10.0f %12.1f %11.1f %9" PRIu64 "\n", r.library.c_str(),
                 r.points, r.build_ms, r.query_ns, r.reported_mb, r.rss_mb, r.mismatches);
  }
  std::fprintf(out,
               "  (reported: the index's own usedMemory(); RSS+: resident growth while building,\n"
               "   which includes FLANN's reordered copy of the points; the points themselves "
               "(%d bytes each in double) are not counted)\n",
               32);
  if (opt.json) {
    json j;
    j["bench"] = "kdtree";
    j["seed"] = opt.seed;
    j["machine"] = {{"nproc", machine.nproc}, {"cpu", machine.cpu}, {"kernel", machine.kernel}};
    j["queries"] = opt.queries;
    json rows = json::array();
    for (const Result& r : all) {
      rows.push_back({{"library", r.library},
                      {"points", r.points},
                      {"build_ms", r.build_ms},
                      {"query_ns", r.query_ns},
                      {"reported_mb", r.reported_mb},
                      {"rss_growth_mb", r.rss_mb},
                      {"mismatches", r.mismatches}});
    }
    j["results"] = rows;
    std::printf("%s\n", j.dump(2).c_str());
  }
  return 0;
}

}  // namespace
}  // namespace trajlib::bench

int main(int argc, char** argv) {
  trajlib::bench::Options opt;
  CLI::App app{
      "bench-kdtree: nanoflann (server/core) against FLANN (PCL's KdTreeFLANN) for exact 1-NN "
      "on 4-D maze points: build time, query time, memory."};
  app.add_option("--sizes", opt.sizes, "point counts")->capture_default_str();
  app.add_option("--queries", opt.queries, "queries per size")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--seed", opt.seed, "seed of the points and queries")->capture_default_str();
  app.add_flag("--json", opt.json, "print one JSON document on stdout (the table goes to stderr)");
  CLI11_PARSE(app, argc, argv);
  try {
    return trajlib::bench::Run(opt);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench-kdtree: %s\n", e.what());
    return 1;
  }
}
