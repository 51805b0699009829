// Tests of point-cloud import and export: PCD round trips, PLY import, outliers, holes, and
// every kind of bad file rejected with an error that names it.
#include "drivers/dog/io/point_cloud_io.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <string>
#include <tuple>

#include "drivers/dog/terrain_generators.h"
#include "tests/support/server_process.h"

namespace trajlib::dog {
namespace {

using trajlib::testing::TempDir;

void Write(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

// Heights equal within float precision, on the same grid.
void ExpectSameMap(const Heightmap& a, const Heightmap& b, double tol) {
  ASSERT_EQ(a.nx(), b.nx());
  ASSERT_EQ(a.ny(), b.ny());
  EXPECT_NEAR(a.x0(), b.x0(), 1e-6);
  EXPECT_NEAR(a.y0(), b.y0(), 1e-6);
  EXPECT_DOUBLE_EQ(a.resolution(), b.resolution());
  double worst = 0;
  for (std::size_t i = 0; i < a.heights().size(); ++i) {
    worst = std::max(worst, std::abs(a.heights()[i] - b.heights()[i]));
  }
  EXPECT_LT(worst, tol);
}

// The import of the kept fuzz input tests/fuzz/crashes-fixed/<target>/<file>, copied into `dir`
// under its format's extension: refused with kInvalidArgument, the message holding `what`.
void ExpectKeptInputRefused(const std::string& dir, const std::string& target,
                            const std::string& file, const std::string& what) {
  const std::string input = trajlib::testing::Slurp(
      std::string(TRAJLIB_SOURCE_DIR) + "/tests/fuzz/crashes-fixed/" + target + "/" + file);
  ASSERT_FALSE(input.empty()) << file;
  const std::string path = dir + "/" + file + (target == "terrain-ply" ? ".ply" : ".pcd");
  Write(path, input);
  auto r = ImportPointCloud(path);
  ASSERT_FALSE(r.ok()) << file;
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << r.status().ToString();
  EXPECT_NE(r.status().message().find(what), std::string::npos) << r.status().ToString();
}

TEST(PointCloudIoTest, PcdRoundTripOfEveryTerrainKind) {
  TempDir dir;
  for (TerrainKind kind :
       {TerrainKind::kFlat, TerrainKind::kModularRocks, TerrainKind::kTruncatedRocks,
        TerrainKind::kSlopes, TerrainKind::kGap, TerrainKind::kBarrier}) {
    TerrainOptions o;
    o.boards = 2;
    auto map = GenerateTerrain(kind, 17, o);
    ASSERT_TRUE(map.ok());
    const std::string path = dir.path() + "/t.pcd";
    ASSERT_TRUE(SaveHeightmapPcd(*map, path).ok());
    auto back = ImportPointCloud(path);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(back->points, map->heights().size());
    EXPECT_EQ(back->filled_cells, 0u) << TerrainKindName(kind);
    EXPECT_EQ(back->outliers, 0u) << TerrainKindName(kind);
    SCOPED_TRACE(std::string(TerrainKindName(kind)));
    ExpectSameMap(*map, back->map, 1e-6);
  }
}

TEST(PointCloudIoTest, AsciiPcdAndPlyImport) {
  TempDir dir;
  Heightmap map(0.1, -0.05, 0.01, 4, 3);
  for (int i = 0; i < 12; ++i) map.mutable_heights()[i] = 0.001 * i;
  ASSERT_TRUE(SaveHeightmapPcd(map, dir.path() + "/a.pcd", /*ascii=*/true).ok());
  RasterOptions o;
  o.resolution = 0.01;
  auto a = ImportPointCloud(dir.path() + "/a.pcd", o);
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  ExpectSameMap(map, a->map, 1e-6);

  // A PLY file of the same points, written by hand.
  std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 12\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n";
  for (int iy = 0; iy < 3; ++iy) {
    for (int ix = 0; ix < 4; ++ix) {
      const Eigen::Vector2d p = map.NodePosition(ix, iy);
      ply.append(std::to_string(p.x())).append(" ").append(std::to_string(p.y())).append(" ");
      ply.append(std::to_string(map.at(ix, iy))).append("\n");
    }
  }
  Write(dir.path() + "/a.PLY", ply);
  auto b = ImportPointCloud(dir.path() + "/a.PLY", o);
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  ExpectSameMap(map, b->map, 1e-6);
}

TEST(PointCloudIoTest, MedianPerCellHolesFilledSpikesRemoved) {
  // A 0.2 x 0.2 m plane at z = 0.05, 2 points per node, with a hole and a spike.
  std::vector<Eigen::Vector3d> pts;
  for (int iy = 0; iy <= 20; ++iy) {
    for (int ix = 0; ix <= 20; ++ix) {
      if (ix >= 8 && ix <= 11 && iy >= 8 && iy <= 11) continue;  // a 4 x 4 hole
      if (ix == 3 && iy == 17) continue;                         // the spike's cell
      const double x = ix * 0.01, y = iy * 0.01;
      pts.emplace_back(x + 0.002, y, 0.05);
      pts.emplace_back(x - 0.002, y, 0.05);
    }
  }
  pts.emplace_back(0.15, 0.15, 0.04);  // a third point in one cell: the median ignores it
  pts.emplace_back(0.03, 0.17, 0.5);   // a spike: the only point of its cell
  RasterOptions o;
  o.resolution = 0.01;
  auto r = RasterizePoints(pts, o, "plane");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const Heightmap& m = r->map;
  EXPECT_EQ(m.nx(), 21);
  EXPECT_EQ(m.ny(), 21);
  EXPECT_EQ(r->filled_cells, 17u);  // the hole and the emptied spike cell
  EXPECT_EQ(r->outliers, 1u);
  for (double h : m.heights()) EXPECT_NEAR(h, 0.05, 1e-12);

  // Without outlier removal the spike stays.
  o.outlier_rule = OutlierRule::kNone;
  auto raw = RasterizePoints(pts, o, "plane");
  ASSERT_TRUE(raw.ok());
  EXPECT_EQ(raw->outliers, 0u);
  EXPECT_EQ(raw->filled_cells, 16u);
  EXPECT_NEAR(raw->map.at(3, 17), 0.5, 1e-12);
}

TEST(PointCloudIoTest, StatisticalOutlierRemovalDropsStrayPoints) {
  std::vector<Eigen::Vector3d> pts;
  for (int iy = 0; iy < 30; ++iy) {
    for (int ix = 0; ix < 30; ++ix) {
      // A jittered grid, as a scan would be (no exactly regular spacing).
      const double jx = 0.001 * std::sin(ix * 7.1 + iy * 3.3);
      const double jy = 0.001 * std::cos(ix * 2.3 + iy * 5.7);
      pts.emplace_back(ix * 0.005 + jx, iy * 0.005 + jy, 0.001 * std::sin(ix * 0.3));
    }
  }
  pts.emplace_back(0.07, 0.07, 0.3);
  pts.emplace_back(0.02, 0.1, -0.25);
  RasterOptions o;
  o.outlier_rule = OutlierRule::kStatistical;
  auto r = RasterizePoints(pts, o, "scan");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_GE(r->outliers, 2u);
  EXPECT_LT(r->outliers, 30u);
  EXPECT_LT(r->map.MaxHeight(), 0.01);
  EXPECT_GT(r->map.MinHeight(), -0.01);
}

TEST(PointCloudIoTest, BadFilesAreRejectedWithTheirName) {
  TempDir dir;
  const std::string d = dir.path();
  auto expect_error = [](const std::string& path, StatusCode code, const std::string& what) {
    auto r = ImportPointCloud(path);
    ASSERT_FALSE(r.ok()) << path;
    EXPECT_EQ(r.status().code(), code) << r.status().ToString();
    EXPECT_NE(r.status().message().find(path), std::string::npos) << r.status().ToString();
    EXPECT_NE(r.status().message().find(what), std::string::npos) << r.status().ToString();
  };
  expect_error(d + "/missing.pcd", StatusCode::kNotFound, "no such file");

  Write(d + "/garbage.pcd", std::string("\x89\x01\xff garbage \0\0\0 bytes\n\x7f", 24));
  expect_error(d + "/garbage.pcd", StatusCode::kInvalidArgument, "PCD");
  Write(d + "/garbage.ply", "ply\nthis is not a header\n\x01\x02\x03");
  expect_error(d + "/garbage.ply", StatusCode::kInvalidArgument, "PLY");
  Write(d + "/zero.pcd", "");
  expect_error(d + "/zero.pcd", StatusCode::kInvalidArgument, "PCD");

  const std::string header =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
  Write(d + "/empty.pcd",
        header + "WIDTH 0\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 0\n" + "DATA ascii\n");
  expect_error(d + "/empty.pcd", StatusCode::kInvalidArgument, "no points");

  Write(d + "/nan.pcd", header + "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\n" +
                            "DATA ascii\n0 0 0\n0.01 0 nan\n0.02 0 0\n");
  expect_error(d + "/nan.pcd", StatusCode::kInvalidArgument, "point 1 is not finite");
  // ... unless asked to skip them.
  RasterOptions skip;
  skip.skip_non_finite = true;
  skip.resolution = 0.01;
  auto skipped = ImportPointCloud(d + "/nan.pcd", skip);
  ASSERT_TRUE(skipped.ok()) << skipped.status().ToString();
  EXPECT_EQ(skipped->skipped_points, 1u);
  EXPECT_EQ(skipped->map.nx(), 3);

  Write(d + "/noz.pcd",
        "# .PCD v0.7\nVERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\n"
        "HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n0 0\n");
  expect_error(d + "/noz.pcd", StatusCode::kInvalidArgument, "'z'");

  // Truncated files: ascii with fewer lines than POINTS, binary cut short, PLY short of
  // vertices.
  Write(d + "/short.pcd", header + "WIDTH 5\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 5\n" +
                              "DATA ascii\n0 0 0\n0.01 0 0\n");
  EXPECT_FALSE(ImportPointCloud(d + "/short.pcd").ok());
  ASSERT_TRUE(SaveHeightmapPcd(Heightmap(0, 0, 0.01, 10, 10), d + "/cut.pcd").ok());
  const std::string full = trajlib::testing::Slurp(d + "/cut.pcd");
  Write(d + "/cut.pcd", full.substr(0, full.size() - 100));
  expect_error(d + "/cut.pcd", StatusCode::kInvalidArgument, "truncated");
  Write(d + "/short.ply",
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
        "property float z\nend_header\n0 0 0\n1 1\n");
  EXPECT_FALSE(ImportPointCloud(d + "/short.ply").ok());
  Write(d + "/nan.ply",
        "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
        "property float z\nend_header\n0 0 0\nnan 1 1\n");
  auto nan_ply = ImportPointCloud(d + "/nan.ply");
  EXPECT_FALSE(nan_ply.ok());

  Write(d + "/cloud.xyz", "0 0 0\n");
  expect_error(d + "/cloud.xyz", StatusCode::kInvalidArgument, ".pcd or .ply");

  // A stray point far away would make a huge grid.
  Write(d + "/far.pcd", header + "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\n" +
                            "DATA ascii\n0 0 0\n1000 1000 0\n");
  expect_error(d + "/far.pcd", StatusCode::kResourceExhausted, "max_nodes");
}

// Found by fuzz-terrain-ply (tests/fuzz/crashes-fixed/terrain-ply/): PCL's readers give back the
// header's point count as it is, and converting a cloud whose data does not match it wrote
// through a null pointer. Such files are refused before the conversion.
TEST(PointCloudIoTest, CloudsWhoseDataDoesNotMatchTheirHeaderAreRefused) {
  TempDir dir;
  const std::string d = dir.path();
  ExpectKeptInputRefused(d, "terrain-ply", "crash-95ccf472d3e14521f9f44b4048f5ac372bde0779",
                         "no points");

  // The same shape by hand: a binary PLY of no vertices followed by two vertices' bytes.
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  Write(d + "/zero.ply", header + std::string(24, '\x01'));
  auto r = ImportPointCloud(d + "/zero.ply");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << r.status().ToString();

  // A good binary PLY of two vertices still imports.
  std::string two = header;
  two.replace(two.find("vertex 0"), 8, "vertex 2");
  const float xyz[6] = {0.0f, 0.0f, 0.0f, 0.01f, 0.0f, 0.0f};
  two.append(reinterpret_cast<const char*>(xyz), sizeof xyz);
  Write(d + "/two.ply", two);
  RasterOptions options;
  options.resolution = 0.01;
  r = ImportPointCloud(d + "/two.ply", options);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->points, 2u);
}

// Found by fuzz-terrain-pcd (tests/fuzz/crashes-fixed/terrain-pcd/crash-69dd...): PCL's header
// reader goes on reading after DATA, and binary data whose first bytes read as a FIELDS line
// made it re-size the fields and use freed memory. Such files are refused before PCL reads
// them; binary data that does not read as a header line still imports.
TEST(PointCloudIoTest, DataThatReadsAsAHeaderLineIsRefused) {
  TempDir dir;
  const std::string d = dir.path();
  ExpectKeptInputRefused(d, "terrain-pcd", "crash-69ddeb22daf3a8d78a4614513a5a7536d34f8cdf",
                         "after DATA, reads as a header line: FIELDS");
  StatusOr<PointCloudImport> r = Status::Internal("not imported yet");

  // The same by hand: three points of binary data that begin "FIELDS z\n", after an empty line
  // and a comment-like line that PCL skips too; then "WIDTH" and "DATA" at the data's start.
  const std::string header =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\n"
      "HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA binary\n";
  for (const std::string start : {"\n#c\nFIELDS z\n", "WIDTH 1\n", "DATA ascii\n"}) {
    std::string data = start;
    data.resize(36, '\x01');
    Write(d + "/hand.pcd", header + data);
    r = ImportPointCloud(d + "/hand.pcd");
    ASSERT_FALSE(r.ok()) << start;
    EXPECT_NE(r.status().message().find("reads as a header line"), std::string::npos)
        << r.status().ToString();
  }

  // Found the same way (crash-6b30...): PCL's header ends at a line of white space alone (a
  // carriage return here, before FIELDS), and PCL then read the data through a null pointer.
  ExpectKeptInputRefused(d, "terrain-pcd", "crash-6b3091b91fc1e6616dd51b32442a2ca1333b43c9",
                         "line 1 of the header is blank");
  Write(d + "/spaces.pcd", "  \n" + header + std::string(36, '\x01'));
  r = ImportPointCloud(d + "/spaces.pcd");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("is blank"), std::string::npos) << r.status().ToString();

  // A HEIGHT of 22 digits (no 64-bit integer), one of 2^32 (the crash-4488... input below, found
  // the same way, had 19 digits: WIDTH x HEIGHT overflowed), a line that begins with a space (PCL
  // would count its words otherwise), a SIZE of 3 and a repeated keyword.
  for (const auto& [from, to, what] :
       {std::tuple<std::string, std::string, std::string>{
            "HEIGHT 1\n", "HEIGHT 1111111111111111111111\n", "bad HEIGHT line"},
        {"HEIGHT 1\n", "HEIGHT 4294967296\n", "WIDTH or HEIGHT above 4294967295"},
        {"FIELDS", " FIELDS", "line 3 begins with white space"},
        {"SIZE 4 4 4", "SIZE 4 3 4", "a SIZE of 3"},
        {"COUNT 1 1 1\n", "COUNT 1 1 1\nFIELDS a b c\n", "line 7 repeats FIELDS"}}) {
    std::string bad = header;
    bad.replace(bad.find(from), from.size(), to);
    Write(d + "/bad.pcd", bad + std::string(36, '\x01'));
    r = ImportPointCloud(d + "/bad.pcd");
    ASSERT_FALSE(r.ok()) << to;
    EXPECT_NE(r.status().message().find(what), std::string::npos) << r.status().ToString();
  }
  // Found the same way (crash-df93...): a COUNT of 777777777771 in a text file of 9 points. PCL
  // allocates the points' bytes (38 GB here) before it reads the data; a file of fewer bytes
  // than the points need (in text, two characters per number) is refused first.
  ExpectKeptInputRefused(d, "terrain-pcd", "crash-df93e9ad1423e0d1c60c7c5aa94867528dac4b50",
                         "truncated PCD file");
  std::string text = header;
  text.replace(text.find("DATA binary"), 11, "DATA ascii");
  Write(d + "/end.pcd", text.substr(0, text.size() - 1));  // ends on "DATA ascii"
  r = ImportPointCloud(d + "/end.pcd");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("nothing after its DATA line"), std::string::npos)
      << r.status().ToString();
  Write(d + "/text.pcd", text + "0 0 0\n0 0 0\n0 0");  // 3 points need 17 bytes at the least
  r = ImportPointCloud(d + "/text.pcd");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("at least 17 of ascii data, the file holds 15"),
            std::string::npos)
      << r.status().ToString();
  ExpectKeptInputRefused(d, "terrain-pcd", "crash-4488843e59ba21ba0260a1a6731d63e63379cd51",
                         "WIDTH or HEIGHT above 4294967295");

  // Binary data of three points whose bytes are no header line imports, with CRLF line ends and
  // empty lines in its header too.
  std::string crlf = header;
  for (std::size_t at = crlf.find('\n'); at != std::string::npos; at = crlf.find('\n', at + 2)) {
    crlf.insert(at, "\r");
  }
  crlf.insert(0, "\n\n");
  const float xyz[9] = {0.0f, 0.0f, 0.0f, 0.01f, 0.0f, 0.0f, 0.02f, 0.0f, 0.0f};
  Write(d + "/good.pcd", crlf + std::string(reinterpret_cast<const char*>(xyz), sizeof xyz));
  RasterOptions options;
  options.resolution = 0.01;
  r = ImportPointCloud(d + "/good.pcd", options);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->points, 3u);
}

// Found by fuzz-terrain-ply (tests/fuzz/crashes-fixed/terrain-ply/oom-ddde...): PCL allocates
// what a PLY header's element count needs before it reads the data, and this 235-byte file
// declares 1.8 billion vertices (22 GB). A count the file's data cannot hold is refused first;
// so is a header line PCL would abort on.
TEST(PointCloudIoTest, APlyFileDeclaringMoreVerticesThanItHoldsIsRefused) {
  TempDir dir;
  const std::string d = dir.path();
  ExpectKeptInputRefused(d, "terrain-ply", "oom-ddde9f2706dec89cfe115176a0bccf2c4cf3371f",
                         "truncated PLY file");
  ExpectKeptInputRefused(d, "terrain-ply", "crash-91d2f275b65cf503662b41c69b89781130622cd9",
                         "begins with white space");

  // By hand, binary: three vertices of 12 bytes hold 36 bytes; 4 declared need 48.
  const std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment c\nelement vertex 4\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  const float xyz[12] = {0.0f, 0.0f, 0.0f, 0.01f, 0.0f, 0.0f, 0.02f, 0.0f, 0.0f, 0.03f, 0, 0};
  Write(d + "/short.ply", header + std::string(reinterpret_cast<const char*>(xyz), 36));
  auto r = ImportPointCloud(d + "/short.ply");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("need at least 48 bytes of data, the file holds 36"),
            std::string::npos)
      << r.status().ToString();
  // ... and the four vertices' 48 bytes import.
  Write(d + "/four.ply", header + std::string(reinterpret_cast<const char*>(xyz), 48));
  RasterOptions options;
  options.resolution = 0.01;
  r = ImportPointCloud(d + "/four.ply", options);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->points, 4u);

  // Text: 2 vertices of "0 0 0" are 11 bytes at the least; an element count that does not fit
  // a 64-bit integer, an unknown property type and an unknown keyword are refused too.
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n";
  Write(d + "/text.ply", text + "0 0 0\n0 0 0");
  r = ImportPointCloud(d + "/text.ply");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("truncated PLY file"), std::string::npos)
      << r.status().ToString();
  Write(d + "/text.ply", text + "0 0 0\n0.01 0 0\n0.02 0 0");
  r = ImportPointCloud(d + "/text.ply", options);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->points, 3u);
  for (const auto& [from, to, what] :
       {std::tuple<std::string, std::string, std::string>{"vertex 3", "vertex 99999999999999999999",
                                                          "an element needs a name and a count"},
        {"property float y", "property quad y", "a property needs a known type"},
        {"element vertex 3", "elephant vertex 3", "'elephant' is not a PLY header keyword"},
        {"format ascii 1.0\nelement vertex 3", "element vertex 3\nformat ascii 1.0",
         "an element before the format line"},
        // Found by fuzz-terrain-ply (crash-91d2...): PCL's obj_info handler asserts that its
        // line begins with the keyword, and PCL's parser had found it after a vertical tab.
        {"element vertex 3", "\vobj_info num_cols 3\nelement vertex 3",
         "line 3: begins with white space"}}) {
    std::string bad = text;
    bad.replace(bad.find(from), from.size(), to);
    Write(d + "/bad.ply", bad + "0 0 0\n0 0 0\n0 0 0\n");
    r = ImportPointCloud(d + "/bad.ply");
    ASSERT_FALSE(r.ok()) << to;
    EXPECT_NE(r.status().message().find(what), std::string::npos) << r.status().ToString();
  }
}

// Found by fuzz-terrain-pcd (tests/fuzz/crashes-fixed/terrain-pcd/): points far apart leave a
// grid of mostly empty cells, and filling them took a pass over the whole grid per ring of
// cells filled (nodes times distance: minutes for this 2-point, 1-million-node file). The fill
// is now linear in the grid.
TEST(PointCloudIoTest, FillingAGridOfFarApartPointsTakesLinearTime) {
  TempDir dir;
  const std::string d = dir.path();
  const std::string timeout = trajlib::testing::Slurp(
      std::string(TRAJLIB_SOURCE_DIR) +
      "/tests/fuzz/crashes-fixed/terrain-pcd/timeout-525814becada58a8edaeeb79a5651ab2c22068d0");
  ASSERT_FALSE(timeout.empty());
  Write(d + "/fuzz.pcd", timeout);
  auto r = ImportPointCloud(d + "/fuzz.pcd");
  ASSERT_TRUE(r.ok()) << r.status().ToString();

  Write(d + "/far.pcd",
        "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
        "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n0 0 0\n5 5 0.1\n");
  const auto start = std::chrono::steady_clock::now();
  r = ImportPointCloud(d + "/far.pcd");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->map.nx(), 1001);
  EXPECT_EQ(r->filled_cells, 1001u * 1001u - 2u);
  // Filled ring by ring from each point: beside a point, its height.
  EXPECT_DOUBLE_EQ(r->map.at(1, 1), 0.0);
  EXPECT_NEAR(r->map.at(999, 999), 0.1, 1e-6);
  EXPECT_LT(seconds, 5.0);  // about 0.1 s; the fill of a pass per ring took minutes
}

TEST(PointCloudIoTest, ExportErrors) {
  TempDir dir;
  Heightmap bad(0, 0, 0.01, 2, 2);
  bad.at(1, 1) = std::nan("");
  EXPECT_EQ(SaveHeightmapPcd(bad, dir.path() + "/x.pcd").code(), StatusCode::kInvalidArgument);
  const Status s = SaveHeightmapPcd(Heightmap(0, 0, 0.01, 2, 2), dir.path() + "/no/such/x.pcd");
  EXPECT_EQ(s.code(), StatusCode::kIo) << s.ToString();
}

}  // namespace
}  // namespace trajlib::dog
