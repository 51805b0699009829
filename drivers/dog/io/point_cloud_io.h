// Terrain point clouds: PCD/PLY scans rasterised into heightmaps, heightmaps written as PCD.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "idl/status.h"

namespace trajlib::dog {

// Points are world-frame (m, z up), as the laser scans of the terrain boards were. PCL is used
// through this file only and never appears in its interface. All functions are thread-compatible
// except that loading silences PCL's own console messages process-wide (our Status says what
// went wrong instead).

/// How outliers are removed before the heightmap is final.
enum class OutlierRule {
  kNone,
  /// Per cell (default): a cell whose height differs from the median of the filled cells in
  /// the (2 * outlier_window + 1)² square around it by more than outlier_threshold is emptied
  /// (and refilled as a hole). Keeps steps and edges (a gap's edge has a majority on its own
  /// side), removes spikes and pits narrower than about outlier_window cells.
  kCellMedian,
  /// pcl::StatisticalOutlierRemoval on the points before rasterising: a point whose mean
  /// distance to its statistical_neighbours nearest points exceeds the global mean by more than
  /// statistical_stddev standard deviations is dropped. Suited to raw scans; on exactly regular
  /// grids (exported heightmaps) it drops edge points, so it is not the default.
  kStatistical,
};

struct RasterOptions {
  double resolution = 0.005;  ///< grid spacing (m), > 0
  OutlierRule outlier_rule = OutlierRule::kCellMedian;
  int outlier_window = 3;           ///< kCellMedian: half-size of the window in cells
  double outlier_threshold = 0.03;  ///< kCellMedian: height difference (m)
  int statistical_neighbours = 16;  ///< kStatistical: k
  double statistical_stddev = 3.0;  ///< kStatistical: multiplier of the standard deviation
  /// Non-finite points are an error (kInvalidArgument) unless this is set; then they are
  /// skipped (organised scans mark missing returns with NaN).
  bool skip_non_finite = false;
  /// Refuse grids with more nodes than this (kResourceExhausted), e.g. a stray point far away.
  std::size_t max_nodes = 20'000'000;
};

/// What an import did, beside the heightmap.
struct PointCloudImport {
  Heightmap map;
  std::size_t points = 0;          ///< finite points read
  std::size_t skipped_points = 0;  ///< non-finite points skipped (skip_non_finite)
  std::size_t outliers = 0;        ///< points (kStatistical) or cells (kCellMedian) removed
  std::size_t filled_cells = 0;    ///< cells without a point, filled in
};

/// Reads a point cloud with PCL (.pcd through pcl::io::loadPCDFile, .ply through
/// pcl::io::loadPLYFile; the extension decides, case-insensitively). The cloud must have x, y
/// and z fields. Errors name the file and the problem, after "<path>: ": kNotFound when the
/// file does not exist; kIo when it cannot be opened (the system's reason); kInvalidArgument for
/// a directory, another extension, a file PCL cannot parse, missing x/y/z fields, an empty
/// cloud, or a non-finite point (its index and coordinates; unless skip_non_finite, see
/// RasterOptions). Never throws.
StatusOr<std::vector<Eigen::Vector3d>> LoadPointCloud(const std::string& path,
                                                      bool skip_non_finite = false,
                                                      std::size_t* skipped = nullptr);

/// Rasterises points into a heightmap: the grid's node (0, 0) is at the smallest x and y of
/// the points, nodes every `resolution`, each point assigned to its nearest node; a node's
/// height is the MEDIAN z of its points (robust to stray returns, unlike the maximum, and
/// exact for one point per node); outliers are removed as options.outlier_rule says; empty
/// nodes are then filled by onion-peel diffusion (each pass gives every empty node with a
/// filled 8-neighbour the mean of its filled 8-neighbours), so holes take the surrounding
/// heights smoothly. `source` names the data in errors. kInvalidArgument for no points, a
/// non-finite point or bad options; kResourceExhausted when the grid would exceed max_nodes.
StatusOr<PointCloudImport> RasterizePoints(const std::vector<Eigen::Vector3d>& points,
                                           const RasterOptions& options = {},
                                           std::string_view source = "points");

/// LoadPointCloud followed by RasterizePoints.
StatusOr<PointCloudImport> ImportPointCloud(const std::string& path,
                                            const RasterOptions& options = {});

/// Writes `map` as a PCD file of pcl::PointXYZ (float32), one point per node in the heightmap's
/// row-major order, organised as width nx × height ny. Binary unless `ascii`. Importing the
/// file at the same resolution gives the same grid (heights to float precision).
/// kInvalidArgument when the map does not Validate; kIo when the file cannot be written.
Status SaveHeightmapPcd(const Heightmap& map, const std::string& path, bool ascii = false);

}  // namespace trajlib::dog
