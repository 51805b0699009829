// Checks of PCD and PLY headers made before PCL reads a file (see the header for why).
#include "drivers/dog/io/point_cloud_headers.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

namespace trajlib::dog {

namespace {

// The words of `line`, split at white space as a C-locale stream reads them.
std::vector<std::string> Words(const std::string& line) {
  std::vector<std::string> w;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    std::size_t j = i;
    while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
    if (j > i) w.push_back(line.substr(i, j - i));
    i = j;
  }
  return w;
}

// Whether `w` is a whole non-negative integer that fits a long long, stored in *out.
bool Count(const std::string& w, long long* out) {
  try {
    std::size_t used = 0;
    *out = std::stoll(w, &used);
    return used == w.size() && *out >= 0;
  } catch (...) {
    return false;
  }
}

// PCL's WIDTH and HEIGHT: 32-bit unsigned integers.
constexpr long long kMaxPcdDimension = 4294967295LL;

// The bytes of a PLY scalar type, 0 for a name that is none.
int PlyTypeBytes(const std::string& type) {
  if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
  if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
  if (type == "int" || type == "uint" || type == "int32" || type == "uint32" || type == "float" ||
      type == "float32") {
    return 4;
  }
  if (type == "double" || type == "float64") return 8;
  return 0;
}

}  // namespace

std::string CheckPcdHeader(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::string line;
  std::size_t fields = 0, sizes = 0, types = 0, counts = 0;
  long long width = -1, height = 1, points = -1;
  std::string data;
  int line_no = 0;
  std::streamoff header_end = 0;
  std::vector<long long> size_values, count_values;
  std::set<std::string> seen;  // the header's keywords so far
  while (data.empty() && std::getline(f, line)) {
    ++line_no;
    if (line_no > 100) return "not a PCD file (no DATA line in its first 100 lines)";
    if (line.empty()) continue;  // PCL skips these, but ends its header at a blank line
    const auto w = Words(line);
    if (w.empty()) {
      return "not a PCD file (line " + std::to_string(line_no) +
             " of the header is blank: PCL's reader would end the header there)";
    }
    if (w[0][0] == '#') continue;
    // PCL splits a header line at spaces, tabs and carriage returns only, keeping an empty first
    // word when the line begins with one: another line begins or splits otherwise there than
    // here (and its FIELDS, say, would count otherwise), so it is refused.
    if (std::isspace(static_cast<unsigned char>(line[0])) ||
        line.find_first_of("\v\f") != std::string::npos) {
      return "not a PCD file (line " + std::to_string(line_no) +
             " begins with white space or holds a vertical tab or form feed)";
    }
    const std::string& key = w[0];
    const std::size_t n = w.size() - 1;
    // PCL takes a keyword's second line over its first, after what the first set up: not meant.
    if (!seen.insert(key).second) {
      return "not a PCD file (line " + std::to_string(line_no) + " repeats " + key + ")";
    }
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS") {
      fields = n;
    } else if (key == "SIZE" || key == "COUNT") {
      auto& values = key == "SIZE" ? size_values : count_values;
      for (std::size_t i = 1; i < w.size(); ++i) {
        long long v = 0;
        if (!Count(w[i], &v)) return "not a PCD file (bad " + key + " line)";
        values.push_back(v);
      }
      (key == "SIZE" ? sizes : counts) = n;
    } else if (key == "TYPE") {
      types = n;
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      long long v = 0;
      if (n != 1 || !Count(w[1], &v)) return "not a PCD file (bad " + key + " line)";
      (key == "WIDTH" ? width : key == "HEIGHT" ? height : points) = v;
    } else if (key == "DATA") {
      if (n != 1) return "not a PCD file (bad DATA line)";
      data = w[1];
      header_end = f.tellg();
    } else {
      std::string what("not a PCD file (line ");
      what.append(std::to_string(line_no)).append(" is not a PCD header line)");
      return what;
    }
  }
  if (data.empty()) return "not a PCD file (no DATA line)";
  // The lines after DATA as PCL's reader goes on reading them: by the first word's prefix.
  static constexpr const char* kHeaderKeywords[] = {"FIELDS", "COLUMNS", "SIZE",   "TYPE",
                                                    "COUNT",  "WIDTH",   "HEIGHT", "VIEWPOINT",
                                                    "POINTS", "DATA"};
  while (std::getline(f, line)) {
    ++line_no;
    const auto w = Words(line);
    if (w.empty()) continue;  // PCL skips empty lines (and stops at blank ones: read on anyway)
    const std::string& key = w[0];
    if (key[0] == '#' || key.rfind("VERSION", 0) == 0) continue;
    for (const char* keyword : kHeaderKeywords) {
      if (key.rfind(keyword, 0) == 0) {
        std::string what("not a PCD file (line ");
        what.append(std::to_string(line_no))
            .append(", after DATA, reads as a header line: ")
            .append(keyword)
            .append(")");
        return what;
      }
    }
    break;
  }
  if (data != "ascii" && data != "binary" && data != "binary_compressed") {
    return "not a PCD file (unknown DATA kind '" + data + "')";
  }
  if (fields == 0 || sizes != fields || types != fields || (counts != 0 && counts != fields)) {
    return "not a PCD file (FIELDS, SIZE, TYPE and COUNT disagree)";
  }
  if (width < 0) return "not a PCD file (no WIDTH)";
  // PCL keeps WIDTH and HEIGHT as 32-bit unsigned integers, and a field's SIZE is 1, 2, 4 or 8.
  if (width > kMaxPcdDimension || height > kMaxPcdDimension) {
    return "not a PCD file (WIDTH or HEIGHT above " + std::to_string(kMaxPcdDimension) + ")";
  }
  const long long cells = width * height;  // both at most 2^32 - 1: no overflow
  if (points < 0) points = cells;
  if (points != cells) return "not a PCD file (POINTS is not WIDTH x HEIGHT)";
  if (points == 0) return "the cloud has no points";
  double point_bytes = 0;  // a COUNT may be any integer: no integer product to overflow
  double values = 0;       // numbers per point
  for (std::size_t i = 0; i < fields; ++i) {
    const long long size = size_values[i];
    if (size != 1 && size != 2 && size != 4 && size != 8) {
      return "not a PCD file (a SIZE of " + std::to_string(size) + ", not 1, 2, 4 or 8)";
    }
    const double count = static_cast<double>(counts == 0 ? 1 : count_values[i]);
    point_bytes += static_cast<double>(size) * count;
    values += count;
  }
  // What the points need of the file at the least, since PCL allocates what the header declares
  // before it reads the data: their bytes in binary; in text a character and a separator per
  // value (the last line may lack its line end); compressed, their bytes over LZF's largest
  // ratio (a back reference of 3 bytes stands for at most 264), after 8 bytes of sizes.
  std::error_code ec;
  const auto file_size = std::filesystem::file_size(path, ec);
  if (ec) return "cannot read its size: " + ec.message();
  // A DATA line the file ends on, with no line end: the stream is past its end, and no data.
  if (header_end < 0) return "truncated PCD file (nothing after its DATA line)";
  const double data_bytes = static_cast<double>(file_size) - static_cast<double>(header_end);
  const double least = data == "binary"  ? static_cast<double>(points) * point_bytes
                       : data == "ascii" ? static_cast<double>(points) * values * 2 - 1
                                         : 8 + static_cast<double>(points) * point_bytes / 88;
  if (data_bytes < least) {
    return "truncated PCD file (fewer bytes than its POINTS need: at least " +
           std::to_string(static_cast<long long>(std::min(least, 9.2e18))) + " of " + data +
           " data, the file holds " +
           std::to_string(static_cast<long long>(std::max(data_bytes, 0.0))) + ")";
  }
  return "";
}

std::string CheckPlyHeader(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::string line;
  int line_no = 0;
  std::string format;
  // Per element: its declared count, the least bytes one instance takes.
  struct Element {
    long long count = 0;
    long long least_bytes = 0;
  };
  std::vector<Element> elements;
  std::streamoff header_end = -1;
  const auto at = [&line_no](const std::string& what) {
    return "not a PLY file (line " + std::to_string(line_no) + ": " + what + ")";
  };
  while (header_end < 0 && std::getline(f, line)) {
    ++line_no;
    if (line_no > 1000) return "not a PLY file (no end_header in its first 1000 lines)";
    const auto w = Words(line);
    if (line_no == 1) {
      if (w.size() != 1 || w[0] != "ply") return "not a PLY file (its first line is not 'ply')";
      continue;
    }
    if (w.empty()) continue;  // PCL's parser ignores blank lines
    // PCL's parser finds the keyword after leading white space, but its obj_info handler splits
    // the line itself and asserts that it begins with the keyword (an abort, found by
    // fuzz-terrain-ply with a vertical tab before obj_info).
    if (std::isspace(static_cast<unsigned char>(line[0]))) return at("begins with white space");
    const std::string& key = w[0];
    if (key == "comment" || key == "obj_info") continue;
    if (key == "format") {
      if (w.size() != 3 ||
          (w[1] != "ascii" && w[1] != "binary_little_endian" && w[1] != "binary_big_endian")) {
        return at("a format of ascii, binary_little_endian or binary_big_endian and a version");
      }
      format = w[1];
    } else if (key == "element") {
      // The format first: an element's least bytes depend on it.
      if (format.empty()) return at("an element before the format line");
      Element e;
      if (w.size() != 3 || !Count(w[2], &e.count)) return at("an element needs a name and a count");
      elements.push_back(e);
    } else if (key == "property") {
      if (elements.empty()) return at("a property before any element");
      const bool list = w.size() == 5 && w[1] == "list";
      if (list ? PlyTypeBytes(w[2]) == 0 || PlyTypeBytes(w[3]) == 0
               : w.size() != 3 || PlyTypeBytes(w[1]) == 0) {
        return at("a property needs a known type and a name");
      }
      // A list may hold no items: its count alone. In text, a number and a separator.
      elements.back().least_bytes += format == "ascii" ? 2 : PlyTypeBytes(w[list ? 2 : 1]);
    } else if (key == "end_header") {
      header_end = f.tellg();
    } else {
      return at("'" + key + "' is not a PLY header keyword");
    }
  }
  if (header_end < 0) return "not a PLY file (no end_header)";
  if (format.empty()) return "not a PLY file (no format line)";
  std::error_code ec;
  const auto file_size = std::filesystem::file_size(path, ec);
  if (ec) return "cannot read its size: " + ec.message();
  const double data_bytes = static_cast<double>(file_size) - static_cast<double>(header_end);
  // What the elements' declared counts need at the least: one byte for an instance of no
  // properties (a line of text), and the last line of text may lack its line end.
  double least = format == "ascii" ? -1 : 0;
  for (const Element& e : elements) {
    least += static_cast<double>(e.count) * static_cast<double>(std::max(e.least_bytes, 1LL));
  }
  if (least > data_bytes) {
    std::string what("truncated PLY file (its elements' counts need at least ");
    what.append(std::to_string(static_cast<long long>(std::min(least, 9.2e18))))
        .append(" bytes of data, the file holds ")
        .append(std::to_string(static_cast<long long>(std::max(data_bytes, 0.0))))
        .append(")");
    return what;
  }
  return "";
}

}  // namespace trajlib::dog
