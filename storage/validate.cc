// Validation of names, library records, trajectories and terrains before anything is stored.
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <string_view>
#include <utility>

#include "idl/utf8.h"
#include "storage/store.h"

namespace trajlib::storage {
namespace {

constexpr size_t kMaxNameBytes = 64;
constexpr uint32_t kMaxDim = 64;
// m; a coarser grid says nothing about where a foot lands.
constexpr double kMaxTerrainResolution = 1.0;
// A tenth of a millimetre: finer is no terrain a robot stands on, and the planners divide their
// reach by it into grid indices.
constexpr double kMinTerrainResolution = 1e-4;

bool IsNameByte(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' ||
         c == '_' || c == '-';
}

std::string Hex(unsigned char c) {
  constexpr char kDigits[] = "0123456789abcdef";
  return {'0', 'x', kDigits[c >> 4], kDigits[c & 0xf]};
}

// A rejected name is echoed back in the message, so bytes a terminal or log would mangle are
// escaped.
std::string Printable(std::string_view s) {
  std::string out;
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7f) {
      out += c;
    } else {
      out += "\\x";
      out += Hex(u).substr(2);
    }
  }
  return out;
}

template <typename Values>
Status CheckFinite(const Values& values, std::string_view field) {
  for (int i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      return Status::InvalidArgument(std::string(field) + "[" + std::to_string(i) + "] is " +
                                     FormatDouble(values[i]));
    }
  }
  return Status::Ok();
}

template <typename Values>
Status CheckNonNegative(const Values& values, std::string_view field) {
  TRAJLIB_RETURN_IF_ERROR(CheckFinite(values, field));
  for (int i = 0; i < values.size(); ++i) {
    if (values[i] < 0) {
      return Status::InvalidArgument(std::string(field) + "[" + std::to_string(i) + "] is " +
                                     FormatDouble(values[i]) + "; must be >= 0");
    }
  }
  return Status::Ok();
}

// discounts and penalties are optional as a whole (empty means all zero) but never partial.
Status CheckPerSegment(int size, uint64_t segments, std::string_view field) {
  if (size != 0 && static_cast<uint64_t>(size) != segments) {
    return Status::InvalidArgument(std::string(field) + " has " + std::to_string(size) +
                                   " values but the trajectory has " + std::to_string(segments) +
                                   " segments; give one per segment or none");
  }
  return Status::Ok();
}

Status CheckDim(uint32_t dim, std::string_view field) {
  if (dim == 0 || dim > kMaxDim) {
    return Status::InvalidArgument(std::string(field) + " is " + std::to_string(dim) +
                                   "; must be 1.." + std::to_string(kMaxDim));
  }
  return Status::Ok();
}

// A text field of a record: at most `max_bytes`, and UTF-8 (a protobuf string that is not is
// refused when the record is read back: the library would be stored and then "damaged").
Status CheckText(const std::string& text, size_t max_bytes, const char* what) {
  if (text.size() > max_bytes) {
    return Status::InvalidArgument(std::string(what) + " has " + std::to_string(text.size()) +
                                   " bytes; at most " + std::to_string(max_bytes));
  }
  const size_t bad = FirstNonUtf8(text);
  if (bad == std::string::npos) return Status::Ok();
  char byte[8];
  std::snprintf(byte, sizeof byte, "0x%02x", static_cast<unsigned char>(text[bad]));
  return Status::InvalidArgument(std::string(what) + " is not UTF-8 (byte " + byte +
                                 " at position " + std::to_string(bad) + ")");
}

// The rules of ValidateLibraryName; `what` ("library name") starts every message.
Status ValidateName(std::string_view name, std::string_view what) {
  if (name.empty()) return Status::InvalidArgument(std::string(what) + " is empty");
  if (name.size() > kMaxNameBytes) {
    return Status::InvalidArgument(std::string(what) + " has " + std::to_string(name.size()) +
                                   " bytes; at most " + std::to_string(kMaxNameBytes));
  }
  for (size_t i = 0; i < name.size(); ++i) {
    if (!IsNameByte(name[i])) {
      return Status::InvalidArgument(std::string(what) + " '" + Printable(name) + "' has byte " +
                                     Hex(static_cast<unsigned char>(name[i])) + " at position " +
                                     std::to_string(i) + "; allowed are A-Z a-z 0-9 . _ -");
    }
  }
  if (name[0] == '.' || name[0] == '-') {
    return Status::InvalidArgument(std::string(what) + " '" + std::string(name) +
                                   "' starts with '" + name[0] + "'");
  }
  return Status::Ok();
}

}  // namespace

// Shortest text that reads back as `v`, so the message shows exactly the value that was sent.
std::string FormatDouble(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  const auto result = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, result.ptr);
}

uint32_t ObservationWidth(const records::Library& library) {
  return 2 * library.state_dim() + library.action_dim();
}

Status ValidateLibraryName(std::string_view name) { return ValidateName(name, "library name"); }

Status ValidateTerrainName(std::string_view name) { return ValidateName(name, "terrain name"); }

Status ValidateTrajectory(const records::Trajectory& t, uint32_t state_dim, uint32_t action_dim) {
  // Guards the divisions below; a library record that passed ValidateLibrary never has 0.
  if (state_dim == 0 || action_dim == 0) {
    return Status::InvalidArgument("library state_dim " + std::to_string(state_dim) +
                                   " and action_dim " + std::to_string(action_dim) +
                                   " must be positive");
  }
  if (t.state_dim() != state_dim) {
    return Status::InvalidArgument("state_dim is " + std::to_string(state_dim) +
                                   " but trajectory has " + std::to_string(t.state_dim()));
  }
  if (t.action_dim() != action_dim) {
    return Status::InvalidArgument("action_dim is " + std::to_string(action_dim) +
                                   " but trajectory has " + std::to_string(t.action_dim()));
  }
  const auto states = static_cast<uint64_t>(t.states_size());
  if (states % state_dim != 0) {
    return Status::InvalidArgument("states has " + std::to_string(states) +
                                   " values, not a whole number of segments of state_dim " +
                                   std::to_string(state_dim));
  }
  const uint64_t segments = states / state_dim;
  if (segments == 0) return Status::InvalidArgument("trajectory has no segments");
  const auto actions = static_cast<uint64_t>(t.actions_size());
  if (actions != segments * action_dim) {
    return Status::InvalidArgument("actions has " + std::to_string(actions) + " values but " +
                                   std::to_string(segments) + " segments of action_dim " +
                                   std::to_string(action_dim) + " need " +
                                   std::to_string(segments * action_dim));
  }
  TRAJLIB_RETURN_IF_ERROR(CheckPerSegment(t.discounts_size(), segments, "discounts"));
  TRAJLIB_RETURN_IF_ERROR(CheckPerSegment(t.penalties_size(), segments, "penalties"));
  TRAJLIB_RETURN_IF_ERROR(CheckPerSegment(t.behaviours_size(), segments, "behaviours"));
  TRAJLIB_RETURN_IF_ERROR(CheckPerSegment(t.transfers_size(), segments, "transfers"));
  TRAJLIB_RETURN_IF_ERROR(CheckFinite(t.states(), "states"));
  TRAJLIB_RETURN_IF_ERROR(CheckFinite(t.actions(), "actions"));
  TRAJLIB_RETURN_IF_ERROR(CheckNonNegative(t.discounts(), "discounts"));
  TRAJLIB_RETURN_IF_ERROR(CheckNonNegative(t.penalties(), "penalties"));
  TRAJLIB_RETURN_IF_ERROR(CheckText(t.note(), kMaxNoteBytes, "note"));
  TRAJLIB_RETURN_IF_ERROR(CheckText(t.label(), kMaxLabelBytes, "label"));
  return Status::Ok();
}

Status ValidateLibrary(const records::Library& library) {
  TRAJLIB_RETURN_IF_ERROR(ValidateLibraryName(library.name()));
  const std::string context = "library '" + library.name() + "'";
  if (library.robot() != records::ROBOT_MAZE && library.robot() != records::ROBOT_DOG) {
    // An open proto3 enum may carry a number with no name.
    std::string robot = records::Robot_Name(library.robot());
    if (robot.empty()) robot = std::to_string(static_cast<int>(library.robot()));
    return Status::InvalidArgument(context + ": robot " + robot +
                                   " is not supported; use ROBOT_MAZE or ROBOT_DOG");
  }
  TRAJLIB_RETURN_IF_ERROR(CheckDim(library.state_dim(), "state_dim").WithContext(context));
  TRAJLIB_RETURN_IF_ERROR(CheckDim(library.action_dim(), "action_dim").WithContext(context));
  const records::Metric& metric = library.metric();
  if (metric.weights_size() != 0) {
    if (static_cast<uint32_t>(metric.weights_size()) != library.state_dim()) {
      return Status::InvalidArgument(
          context + ": metric has " + std::to_string(metric.weights_size()) +
          " weights but state_dim is " + std::to_string(library.state_dim()) +
          "; give one per state coordinate or none");
    }
    for (int i = 0; i < metric.weights_size(); ++i) {
      const double w = metric.weights(i);
      if (!std::isfinite(w) || w <= 0) {
        return Status::InvalidArgument(context + ": metric weights[" + std::to_string(i) + "] is " +
                                       FormatDouble(w) + "; must be finite and > 0");
      }
    }
  }
  TRAJLIB_RETURN_IF_ERROR(CheckText(library.kind(), kMaxKindBytes, "kind").WithContext(context));
  TRAJLIB_RETURN_IF_ERROR(
      CheckText(library.environment_id(), kMaxEnvironmentIdBytes, "environment_id")
          .WithContext(context));
  TRAJLIB_RETURN_IF_ERROR(
      CheckText(library.description(), kMaxDescriptionBytes, "description").WithContext(context));
  TRAJLIB_RETURN_IF_ERROR(
      CheckText(library.environment(), kMaxEnvironmentBytes, "environment").WithContext(context));
  // group_size 0 means one group of all coordinates.
  if (metric.group_size() != 0 && library.state_dim() % metric.group_size() != 0) {
    return Status::InvalidArgument(
        context + ": metric group_size " + std::to_string(metric.group_size()) +
        " does not divide state_dim " + std::to_string(library.state_dim()));
  }
  return Status::Ok();
}

Status ValidateTerrain(const records::Terrain& terrain) {
  TRAJLIB_RETURN_IF_ERROR(ValidateTerrainName(terrain.name()));
  const std::string context = "terrain '" + terrain.name() + "'";
  auto bad = [&](const std::string& what) {
    return Status::InvalidArgument(context + ": " + what);
  };
  const double resolution = terrain.resolution();
  if (!std::isfinite(resolution) || !(resolution >= kMinTerrainResolution) ||
      resolution > kMaxTerrainResolution) {
    return bad("resolution is " + FormatDouble(resolution) + "; must be finite and in [" +
               FormatDouble(kMinTerrainResolution) + ", " + FormatDouble(kMaxTerrainResolution) +
               "] m");
  }
  if (!std::isfinite(terrain.x0())) {
    return bad("x0 is not finite (" + FormatDouble(terrain.x0()) + ")");
  }
  if (!std::isfinite(terrain.y0())) {
    return bad("y0 is not finite (" + FormatDouble(terrain.y0()) + ")");
  }
  for (const auto& [axis, corner] :
       {std::pair{"x0", terrain.x0()}, std::pair{"y0", terrain.y0()}}) {
    if (std::abs(corner) > kMaxTerrainCoordinate) {
      return bad(std::string(axis) + " is " + FormatDouble(corner) + " m; must be within " +
                 FormatDouble(kMaxTerrainCoordinate) + " m of 0 (a course's own frame)");
    }
  }
  if (terrain.nx() < 2) return bad("nx is " + std::to_string(terrain.nx()) + "; must be >= 2");
  if (terrain.ny() < 2) return bad("ny is " + std::to_string(terrain.ny()) + "; must be >= 2");
  const uint64_t nodes = static_cast<uint64_t>(terrain.nx()) * terrain.ny();
  if (nodes > kMaxTerrainNodes) {
    return bad("nx * ny is " + std::to_string(nodes) + " nodes; at most " +
               std::to_string(kMaxTerrainNodes));
  }
  for (const auto& [axis, n] : {std::pair{"x", terrain.nx()}, std::pair{"y", terrain.ny()}}) {
    const double extent = (static_cast<double>(n) - 1) * resolution;
    if (extent > kMaxTerrainExtent) {
      return bad("it is " + FormatDouble(extent) + " m long along " + axis + "; at most " +
                 FormatDouble(kMaxTerrainExtent) + " m");
    }
  }
  // Text of any length (a source is a file path), but UTF-8.
  constexpr size_t kAnyLength = std::numeric_limits<size_t>::max();
  TRAJLIB_RETURN_IF_ERROR(CheckText(terrain.source(), kAnyLength, "source").WithContext(context));
  TRAJLIB_RETURN_IF_ERROR(
      CheckText(terrain.description(), kAnyLength, "description").WithContext(context));
  const auto heights = static_cast<uint64_t>(terrain.heights_size());
  if (heights != nodes) {
    return bad("heights has " + std::to_string(heights) + " values but nx * ny is " +
               std::to_string(nodes));
  }
  for (int i = 0; i < terrain.heights_size(); ++i) {
    if (!std::isfinite(terrain.heights(i))) {
      return bad("heights[" + std::to_string(i) + "] is not finite (" +
                 FormatDouble(terrain.heights(i)) + ")");
    }
  }
  return Status::Ok();
}

Status ValidateTransferBasis(const records::TransferBasis& basis) {
  TRAJLIB_RETURN_IF_ERROR(ValidateTerrainName(basis.name()));
  const std::string context = "transfer basis '" + basis.name() + "'";
  auto bad = [&](const std::string& what) {
    return Status::InvalidArgument(context + ": " + what);
  };
  const uint64_t size = basis.feature_size(), k = basis.components();
  if (size == 0) return bad("feature_size is 0");
  if (k == 0) return bad("components is 0");
  if (static_cast<uint64_t>(basis.mean_size()) != size) {
    return bad("mean has " + std::to_string(basis.mean_size()) + " values, feature_size is " +
               std::to_string(size));
  }
  if (static_cast<uint64_t>(basis.basis_size()) != size * k) {
    return bad("basis has " + std::to_string(basis.basis_size()) +
               " values, feature_size * components is " + std::to_string(size * k));
  }
  if (static_cast<uint64_t>(basis.energy_size()) < k) {
    return bad("energy has " + std::to_string(basis.energy_size()) + " values, fewer than the " +
               std::to_string(k) + " components");
  }
  TRAJLIB_RETURN_IF_ERROR(CheckFinite(basis.mean(), "mean").WithContext(context));
  TRAJLIB_RETURN_IF_ERROR(CheckFinite(basis.basis(), "basis").WithContext(context));
  TRAJLIB_RETURN_IF_ERROR(CheckFinite(basis.energy(), "energy").WithContext(context));
  return Status::Ok();
}

}  // namespace trajlib::storage
