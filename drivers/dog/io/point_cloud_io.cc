// Terrain point clouds through PCL (the only file of trajlib_dog that includes PCL).
#include "drivers/dog/io/point_cloud_io.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>

#include "drivers/dog/io/point_cloud_headers.h"

namespace trajlib::dog {

namespace {

std::string Prefixed(std::string_view source, std::string_view what) {
  std::string m(source);
  m.append(": ");
  m.append(what);
  return m;
}

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return std::string(buf);
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

double Median(std::vector<double>* v) {
  const std::size_t n = v->size();
  std::nth_element(v->begin(), v->begin() + n / 2, v->end());
  const double hi = (*v)[n / 2];
  if (n % 2 == 1) return hi;
  const double lo = *std::max_element(v->begin(), v->begin() + n / 2);
  return 0.5 * (lo + hi);
}

Status CheckOptions(const RasterOptions& o, std::string_view source) {
  if (!std::isfinite(o.resolution) || !(o.resolution > 0)) {
    return Status::InvalidArgument(Prefixed(source, "resolution must be a positive number"));
  }
  if (o.outlier_window < 1 || !(o.outlier_threshold > 0)) {
    return Status::InvalidArgument(
        Prefixed(source, "outlier_window must be >= 1 and outlier_threshold > 0"));
  }
  if (o.statistical_neighbours < 1 || !(o.statistical_stddev > 0)) {
    return Status::InvalidArgument(
        Prefixed(source, "statistical_neighbours must be >= 1 and statistical_stddev > 0"));
  }
  return Status::Ok();
}

// Empties cells that differ from the median of their filled neighbourhood by more than the
// threshold. Decisions are made on the original heights, so the result does not depend on the
// order of the scan.
std::size_t RemoveOutlierCells(const RasterOptions& o, int nx, int ny, std::vector<double>* h,
                               std::vector<char>* known) {
  const int w = o.outlier_window;
  std::vector<char> drop(known->size(), 0);
  std::vector<double> window;
  std::size_t removed = 0;
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) {
      const std::size_t i = static_cast<std::size_t>(iy) * nx + ix;
      if (!(*known)[i]) continue;
      window.clear();
      for (int jy = std::max(0, iy - w); jy <= std::min(ny - 1, iy + w); ++jy) {
        for (int jx = std::max(0, ix - w); jx <= std::min(nx - 1, ix + w); ++jx) {
          const std::size_t j = static_cast<std::size_t>(jy) * nx + jx;
          if ((*known)[j]) window.push_back((*h)[j]);
        }
      }
      if (window.size() < 3) continue;  // too little around it to judge
      if (std::abs((*h)[i] - Median(&window)) > o.outlier_threshold) {
        drop[i] = 1;
        ++removed;
      }
    }
  }
  for (std::size_t i = 0; i < drop.size(); ++i) {
    if (drop[i]) (*known)[i] = 0;
  }
  return removed;
}

// Onion-peel diffusion: each pass fills every empty cell that has filled 8-neighbours with
// their mean (the neighbours filled before that pass); repeats until no cell is empty. Needs at
// least one filled cell. A pass looks only at the empty neighbours of the cells the pass
// before filled (the only empty cells that can have a filled neighbour), so the whole fill is
// O(nx * ny) however far the filled cells are apart.
std::size_t FillHoles(int nx, int ny, std::vector<double>* h, std::vector<char>* known) {
  const std::size_t cells = static_cast<std::size_t>(nx) * ny;
  std::vector<char> queued(cells, 0);  // in `frontier` for the next pass
  std::vector<std::size_t> frontier;
  // The empty 8-neighbours of cell i not queued yet, queued.
  const auto queue_neighbours = [&](std::size_t i) {
    const int ix = static_cast<int>(i % nx);
    const int iy = static_cast<int>(i / nx);
    for (int jy = std::max(0, iy - 1); jy <= std::min(ny - 1, iy + 1); ++jy) {
      for (int jx = std::max(0, ix - 1); jx <= std::min(nx - 1, ix + 1); ++jx) {
        const std::size_t j = static_cast<std::size_t>(jy) * nx + jx;
        if (!(*known)[j] && !queued[j]) {
          queued[j] = 1;
          frontier.push_back(j);
        }
      }
    }
  };
  for (std::size_t i = 0; i < cells; ++i) {
    if ((*known)[i]) queue_neighbours(i);
  }
  std::size_t filled = 0;
  std::vector<std::pair<std::size_t, double>> updates;
  while (!frontier.empty()) {
    // Row-major order within a pass, as a sweep over the grid would visit them.
    std::sort(frontier.begin(), frontier.end());
    updates.clear();
    for (const std::size_t i : frontier) {
      const int ix = static_cast<int>(i % nx);
      const int iy = static_cast<int>(i / nx);
      double sum = 0;
      int n = 0;
      for (int jy = std::max(0, iy - 1); jy <= std::min(ny - 1, iy + 1); ++jy) {
        for (int jx = std::max(0, ix - 1); jx <= std::min(nx - 1, ix + 1); ++jx) {
          const std::size_t j = static_cast<std::size_t>(jy) * nx + jx;
          if ((*known)[j]) {
            sum += (*h)[j];
            ++n;
          }
        }
      }
      if (n > 0) updates.emplace_back(i, sum / n);
    }
    frontier.clear();
    for (const auto& [i, v] : updates) {
      (*h)[i] = v;
      (*known)[i] = 1;
      queued[i] = 0;
    }
    for (const auto& [i, v] : updates) queue_neighbours(i);
    filled += updates.size();
  }
  return filled;
}

// What is wrong with the layout of a cloud PCL read, "" when pcl::fromPCLPointCloud2 may
// convert it: PCL's readers give back the header's counts as they are (a PLY file of
// `element vertex 0` followed by data, say), and the conversion indexes the data by them
// unchecked. So: at least one point; every field within a point's point_step bytes; rows of at
// least width * point_step bytes; exactly height rows of row_step bytes of data.
std::string CheckCloudLayout(const pcl::PCLPointCloud2& blob) {
  if (blob.width == 0 || blob.height == 0) return "the cloud has no points";
  if (blob.point_step == 0) return "the cloud's points are 0 bytes";
  for (const pcl::PCLPointField& f : blob.fields) {
    const uint64_t size =
        static_cast<uint64_t>(pcl::getFieldSize(f.datatype)) * (f.count == 0 ? 1 : f.count);
    if (size == 0 || static_cast<uint64_t>(f.offset) + size > blob.point_step) {
      return "field '" + f.name + "' lies outside its point";
    }
  }
  const uint64_t row_bytes = static_cast<uint64_t>(blob.width) * blob.point_step;
  if (blob.row_step < row_bytes) return "the cloud's rows are shorter than their points";
  if (static_cast<uint64_t>(blob.height) * blob.row_step != blob.data.size()) {
    return "the cloud holds " + std::to_string(blob.data.size()) + " bytes of data, not the " +
           std::to_string(static_cast<uint64_t>(blob.height) * blob.row_step) + " its header gives";
  }
  return "";
}

}  // namespace

StatusOr<std::vector<Eigen::Vector3d>> LoadPointCloud(const std::string& path, bool skip_non_finite,
                                                      std::size_t* skipped) {
  if (skipped != nullptr) *skipped = 0;
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    return Status::InvalidArgument(Prefixed(path, "is a directory, not a point cloud"));
  }
  if (!std::filesystem::is_regular_file(path, ec)) {
    return Status::NotFound(Prefixed(path, "no such file"));
  }
  if (!std::ifstream(path).good()) {
    return Status::Io(Prefixed(path, std::string("cannot be opened: ") + std::strerror(errno)));
  }
  const std::string ext = Lower(std::filesystem::path(path).extension().string());
  if (ext != ".pcd" && ext != ".ply") {
    return Status::InvalidArgument(
        Prefixed(path, "unknown point-cloud format (expected a .pcd or .ply file)"));
  }
  if (const std::string problem = ext == ".pcd" ? CheckPcdHeader(path) : CheckPlyHeader(path);
      !problem.empty()) {
    return Status::InvalidArgument(Prefixed(path, problem));
  }
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  pcl::PCLPointCloud2 blob;
  int rc = -1;
  try {
    rc = ext == ".pcd" ? pcl::io::loadPCDFile(path, blob) : pcl::io::loadPLYFile(path, blob);
  } catch (const std::exception& e) {
    return Status::InvalidArgument(Prefixed(path, std::string("PCL cannot read it: ") + e.what()));
  } catch (...) {
    return Status::InvalidArgument(Prefixed(path, "PCL cannot read it"));
  }
  if (rc < 0) {
    return Status::InvalidArgument(
        Prefixed(path, ext == ".pcd" ? "not a readable PCD file" : "not a readable PLY file"));
  }
  for (const char* f : {"x", "y", "z"}) {
    if (pcl::getFieldIndex(blob, f) < 0) {
      std::string what("the cloud has no '");
      what.append(f).append("' field");
      return Status::InvalidArgument(Prefixed(path, what));
    }
  }
  if (const std::string problem = CheckCloudLayout(blob); !problem.empty()) {
    return Status::InvalidArgument(Prefixed(path, problem));
  }
  pcl::PointCloud<pcl::PointXYZ> cloud;
  try {
    pcl::fromPCLPointCloud2(blob, cloud);
  } catch (...) {
    return Status::InvalidArgument(Prefixed(path, "the x, y, z fields cannot be converted"));
  }
  if (cloud.empty()) return Status::InvalidArgument(Prefixed(path, "the cloud has no points"));
  std::vector<Eigen::Vector3d> points;
  points.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const pcl::PointXYZ& p = cloud[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      if (skip_non_finite) {
        if (skipped != nullptr) ++*skipped;
        continue;
      }
      std::string what("point ");
      what.append(std::to_string(i)).append(" is not finite (");
      what.append(Fmt(p.x)).append(", ").append(Fmt(p.y)).append(", ").append(Fmt(p.z));
      what.append(")");
      return Status::InvalidArgument(Prefixed(path, what));
    }
    points.emplace_back(p.x, p.y, p.z);
  }
  if (points.empty()) {
    return Status::InvalidArgument(Prefixed(path, "the cloud has no finite points"));
  }
  return points;
}

StatusOr<PointCloudImport> RasterizePoints(const std::vector<Eigen::Vector3d>& input,
                                           const RasterOptions& options, std::string_view source) {
  TRAJLIB_RETURN_IF_ERROR(CheckOptions(options, source));
  if (input.empty()) return Status::InvalidArgument(Prefixed(source, "no points"));
  for (std::size_t i = 0; i < input.size(); ++i) {
    if (!input[i].allFinite()) {
      std::string what("point ");
      what.append(std::to_string(i)).append(" is not finite");
      return Status::InvalidArgument(Prefixed(source, what));
    }
  }
  PointCloudImport result;
  result.points = input.size();
  const std::vector<Eigen::Vector3d>* points = &input;
  std::vector<Eigen::Vector3d> kept;
  if (options.outlier_rule == OutlierRule::kStatistical &&
      input.size() > static_cast<std::size_t>(options.statistical_neighbours)) {
    auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    cloud->reserve(input.size());
    for (const auto& p : input) {
      cloud->push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                     static_cast<float>(p.z())));
    }
    pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
    sor.setInputCloud(cloud);
    sor.setMeanK(options.statistical_neighbours);
    sor.setStddevMulThresh(options.statistical_stddev);
    pcl::Indices inliers;
    try {
      sor.filter(inliers);
    } catch (...) {
      return Status::Internal(Prefixed(source, "statistical outlier removal failed"));
    }
    kept.reserve(inliers.size());
    for (auto i : inliers) kept.push_back(input[static_cast<std::size_t>(i)]);
    result.outliers = input.size() - kept.size();
    if (kept.empty()) {
      return Status::InvalidArgument(Prefixed(source, "every point is an outlier"));
    }
    points = &kept;
  }
  double xmin = (*points)[0].x(), xmax = xmin, ymin = (*points)[0].y(), ymax = ymin;
  for (const auto& p : *points) {
    xmin = std::min(xmin, p.x());
    xmax = std::max(xmax, p.x());
    ymin = std::min(ymin, p.y());
    ymax = std::max(ymax, p.y());
  }
  const double res = options.resolution;
  const double cx = std::round((xmax - xmin) / res) + 1;
  const double cy = std::round((ymax - ymin) / res) + 1;
  if (cx * cy > static_cast<double>(options.max_nodes)) {
    std::string what("a ");
    what.append(Fmt(xmax - xmin)).append(" x ").append(Fmt(ymax - ymin));
    what.append(" m cloud at ").append(Fmt(res)).append(" m needs ").append(Fmt(cx * cy));
    what.append(" nodes, more than max_nodes");
    return Status::ResourceExhausted(Prefixed(source, what));
  }
  const int nx = static_cast<int>(cx), ny = static_cast<int>(cy);
  const std::size_t n = static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny);
  // Bucket z by node (counting sort: offsets, then values), then take each node's median.
  std::vector<std::size_t> node_of(points->size());
  std::vector<std::size_t> count(n + 1, 0);
  for (std::size_t k = 0; k < points->size(); ++k) {
    const auto& p = (*points)[k];
    const int ix = std::clamp(static_cast<int>(std::lround((p.x() - xmin) / res)), 0, nx - 1);
    const int iy = std::clamp(static_cast<int>(std::lround((p.y() - ymin) / res)), 0, ny - 1);
    node_of[k] = static_cast<std::size_t>(iy) * nx + ix;
    ++count[node_of[k] + 1];
  }
  for (std::size_t i = 0; i < n; ++i) count[i + 1] += count[i];
  std::vector<double> z(points->size());
  std::vector<std::size_t> next(count.begin(), count.end() - 1);
  for (std::size_t k = 0; k < points->size(); ++k) z[next[node_of[k]]++] = (*points)[k].z();
  std::vector<double> h(n, 0.0);
  std::vector<char> known(n, 0);
  std::vector<double> cell;
  for (std::size_t i = 0; i < n; ++i) {
    if (count[i + 1] == count[i]) continue;
    cell.assign(z.begin() + static_cast<std::ptrdiff_t>(count[i]),
                z.begin() + static_cast<std::ptrdiff_t>(count[i + 1]));
    h[i] = Median(&cell);
    known[i] = 1;
  }
  if (options.outlier_rule == OutlierRule::kCellMedian) {
    result.outliers = RemoveOutlierCells(options, nx, ny, &h, &known);
  }
  if (std::none_of(known.begin(), known.end(), [](char k) { return k != 0; })) {
    return Status::InvalidArgument(Prefixed(source, "no cell is left after outlier removal"));
  }
  result.filled_cells = FillHoles(nx, ny, &h, &known);
  result.map = Heightmap(xmin, ymin, res, nx, ny, std::move(h));
  return result;
}

StatusOr<PointCloudImport> ImportPointCloud(const std::string& path, const RasterOptions& options) {
  std::size_t skipped = 0;
  TRAJLIB_ASSIGN_OR_RETURN(auto points, LoadPointCloud(path, options.skip_non_finite, &skipped));
  TRAJLIB_ASSIGN_OR_RETURN(PointCloudImport result, RasterizePoints(points, options, path));
  result.skipped_points = skipped;
  return result;
}

Status SaveHeightmapPcd(const Heightmap& map, const std::string& path, bool ascii) {
  TRAJLIB_RETURN_IF_ERROR(map.Validate(path));
  pcl::PointCloud<pcl::PointXYZ> cloud;
  cloud.width = static_cast<std::uint32_t>(map.nx());
  cloud.height = static_cast<std::uint32_t>(map.ny());
  cloud.is_dense = true;
  cloud.points.resize(static_cast<std::size_t>(map.nx()) * static_cast<std::size_t>(map.ny()));
  for (int iy = 0; iy < map.ny(); ++iy) {
    for (int ix = 0; ix < map.nx(); ++ix) {
      const Eigen::Vector2d p = map.NodePosition(ix, iy);
      cloud.points[map.Index(ix, iy)] = pcl::PointXYZ(
          static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(map.at(ix, iy)));
    }
  }
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  int rc = -1;
  try {
    rc = ascii ? pcl::io::savePCDFileASCII(path, cloud) : pcl::io::savePCDFileBinary(path, cloud);
  } catch (const std::exception& e) {
    return Status::Io(Prefixed(path, std::string("cannot be written: ") + e.what()));
  } catch (...) {
    return Status::Io(Prefixed(path, "cannot be written"));
  }
  if (rc < 0) return Status::Io(Prefixed(path, "cannot be written"));
  return Status::Ok();
}

}  // namespace trajlib::dog
