// The layout check: every dependency in the tree is in the allowed table.
//
// The table is tests/layout/dependencies.md (and, row for row, the README's "How it is built").
// Each row names a target, the folder its sources are in, and what it may depend on: trajlib
// targets and external libraries by the names below (kExternals). The checks:
//  - every target CMake defines is a row (or a test program, named *_tests), every row a target
//    (but for the targets of an optional library, such as Fast DDS, in a build without it);
//  - each target's direct link dependencies, as CMake itself reports them (`cmake --graphviz`
//    on the build tree), are among its row's;
//  - each source file's #include lines name only headers of its folder's targets, of what those
//    targets may depend on, or of the standard library and the system (test sources, *_test.cc
//    and the folders of test programs, may include anything);
//  - no header includes OMPL's, MuJoCo's, PCL's or FCL's headers (they stay in .cc files);
//  - trajlib-server's whole link closure holds no MuJoCo and no PCL.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#ifndef TRAJLIB_SOURCE_DIR
#error "TRAJLIB_SOURCE_DIR must be defined"
#endif
#ifndef TRAJLIB_BUILD_DIR
#error "TRAJLIB_BUILD_DIR must be defined"
#endif
#ifndef TRAJLIB_CMAKE_COMMAND
#error "TRAJLIB_CMAKE_COMMAND must be defined"
#endif

namespace fs = std::filesystem;

namespace {

constexpr const char* kTablePath = "tests/layout/dependencies.md";
constexpr const char* kAny = "*";  // a row that may depend on anything (test programs)

// External libraries by the name the table uses: the CMake node names (exact, or a prefix
// ending in '*') and the #include prefixes that belong to each.
struct External {
  const char* name;
  std::vector<std::string> cmake;     // node labels; "x*" matches a prefix
  std::vector<std::string> includes;  // prefixes of <...> includes
  bool optional = false;              // built only when installed: its rows' targets may be missing
};

const std::vector<External>& Externals() {
  static const std::vector<External> kExternals = {
      {"CycloneDDS", {"CycloneDDS::ddsc"}, {"dds/"}},
      {"protobuf", {"protobuf::libprotobuf", "protobuf::protoc"}, {"google/protobuf/"}},
      {"SQLite", {"SQLite::SQLite3"}, {"sqlite3.h"}},
      {"libpqxx", {"PkgConfig::PQXX"}, {"pqxx/", "libpq-fe.h"}},
      {"Eigen", {"Eigen3::Eigen"}, {"Eigen/"}},
      {"nanoflann", {"nanoflann::nanoflann"}, {"nanoflann.hpp"}},
      // ${OMPL_LIBRARIES}: OMPL and the Boost and ODE libraries it is linked with.
      {"OMPL",
       {"*/libompl.so", "*/libboost_filesystem.so", "*/libboost_serialization.so",
        "*/libboost_system.so", "ode"},
       {"ompl/"}},
      {"spdlog", {"spdlog::spdlog"}, {"spdlog/"}},
      {"CLI11", {"CLI11::CLI11"}, {"CLI/"}},
      {"nlohmann_json", {"nlohmann_json::nlohmann_json"}, {"nlohmann/"}},
      {"Threads", {"Threads::Threads"}, {}},
      {"Cairo", {"PkgConfig::CAIRO"}, {"cairo.h", "cairo-"}},
      {"cpp-httplib", {"PkgConfig::HTTPLIB"}, {"httplib.h"}},
      {"MuJoCo", {"mujoco::mujoco"}, {"mujoco/"}},
      {"FCL", {"fcl"}, {"fcl/"}},
      {"PCL", {"pcl_*"}, {"pcl/"}},
      {"FLANN", {"FLANN::FLANN"}, {"flann/"}},
      {"GTest", {"GTest::*"}, {"gtest/", "gmock/"}},
      // clients/fastdds, built only when Fast DDS is installed (TRAJLIB_HAVE_FASTDDS).
      {"FastDDS", {"fastrtps", "fastcdr"}, {"fastdds/", "fastrtps/", "fastcdr/"}, true},
  };
  return kExternals;
}

bool Matches(const std::string& pattern, const std::string& label) {
  if (!pattern.empty() && pattern.front() == '*') {
    const std::string tail = pattern.substr(1);
    return label.size() >= tail.size() &&
           label.compare(label.size() - tail.size(), tail.size(), tail) == 0;
  }
  if (!pattern.empty() && pattern.back() == '*') {
    return label.rfind(pattern.substr(0, pattern.size() - 1), 0) == 0;
  }
  return label == pattern;
}

// The table's name for a CMake node that is not a trajlib target, or "" when unknown.
std::string ExternalOfNode(const std::string& label) {
  for (const External& e : Externals()) {
    for (const std::string& p : e.cmake) {
      if (Matches(p, label)) return e.name;
    }
  }
  return "";
}

// Whether `name` is an optional external (External::optional).
bool IsOptionalExternal(const std::string& name) {
  for (const External& e : Externals()) {
    if (e.optional && name == e.name) return true;
  }
  return false;
}

std::string ExternalOfInclude(const std::string& header) {
  for (const External& e : Externals()) {
    for (const std::string& p : e.includes) {
      if (header.rfind(p, 0) == 0) return e.name;
    }
  }
  return "";
}

std::string Trim(std::string s) {
  const auto not_space = [](unsigned char c) { return !std::isspace(c); };
  s.erase(s.begin(), std::find_if(s.begin(), s.end(), not_space));
  s.erase(std::find_if(s.rbegin(), s.rend(), not_space).base(), s.end());
  return s;
}

// "`a`, `b` (note)" -> {"a", "b"}: the names in backticks of a cell.
std::vector<std::string> Names(const std::string& cell) {
  std::vector<std::string> names;
  static const std::regex kTick("`([^`]+)`");
  for (auto it = std::sregex_iterator(cell.begin(), cell.end(), kTick);
       it != std::sregex_iterator(); ++it) {
    names.push_back((*it)[1]);
  }
  return names;
}

std::vector<std::string> Cells(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  for (size_t i = 1; i < line.size(); ++i) {  // line starts with '|'
    if (line[i] == '|') {
      cells.push_back(Trim(cell));
      cell.clear();
    } else {
      cell += line[i];
    }
  }
  return cells;
}

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

constexpr const char* kHeader = "| target | folder | what it is | may depend on |";

// The table's lines (header, rule and rows) as they stand in `text`; empty when absent.
std::vector<std::string> TableLines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::string line;
  bool in_table = false;
  while (std::getline(in, line)) {
    if (!in_table && Trim(line) == kHeader) in_table = true;
    if (in_table) {
      if (line.empty() || line[0] != '|') break;
      lines.push_back(line);
    }
  }
  return lines;
}

struct Row {
  std::vector<std::string> targets;
  std::string folder;
  std::set<std::string> allowed;
  bool any = false;
};

struct Table {
  std::vector<Row> rows;
  std::map<std::string, const Row*> by_target;
  std::map<std::string, std::vector<const Row*>> by_folder;

  /// The trajlib targets reachable from `targets` through the table's rows (externals are not
  /// followed).
  std::set<std::string> Closure(const std::set<std::string>& targets) const {
    std::set<std::string> seen;
    std::vector<std::string> todo(targets.begin(), targets.end());
    while (!todo.empty()) {
      const std::string t = todo.back();
      todo.pop_back();
      const auto row = by_target.find(t);
      if (row == by_target.end() || !seen.insert(t).second) continue;
      todo.insert(todo.end(), row->second->allowed.begin(), row->second->allowed.end());
    }
    return seen;
  }

  /// The rows of a folder: its own, or else those of the nearest enclosing folder whose row
  /// may depend on anything (the tests' folders cover their subfolders). Null when none.
  const std::vector<const Row*>* RowsOf(std::string folder) const {
    const auto exact = by_folder.find(folder);
    if (exact != by_folder.end()) return &exact->second;
    while (!folder.empty()) {
      const size_t slash = folder.rfind('/');
      folder = slash == std::string::npos ? "" : folder.substr(0, slash);
      const auto it = by_folder.find(folder);
      if (it != by_folder.end()) {
        const bool any =
            std::all_of(it->second.begin(), it->second.end(), [](const Row* r) { return r->any; });
        return any ? &it->second : nullptr;
      }
    }
    return nullptr;
  }
};

Table ParseTable(const std::vector<std::string>& lines) {
  Table t;
  for (size_t i = 2; i < lines.size(); ++i) {  // after the header and its rule
    const std::vector<std::string> cells = Cells(lines[i]);
    if (cells.size() != 4) {
      ADD_FAILURE() << kTablePath << ": a row needs 4 cells: " << lines[i];
      continue;
    }
    Row r;
    r.targets = Names(cells[0]);
    const std::vector<std::string> folders = Names(cells[1]);
    if (folders.size() != 1) {
      ADD_FAILURE() << kTablePath << ": a row needs one folder in backticks: " << lines[i];
      continue;
    }
    r.folder = folders[0];
    while (!r.folder.empty() && r.folder.back() == '/') r.folder.pop_back();
    for (const std::string& n : Names(cells[3])) {
      if (n == kAny) r.any = true;
      r.allowed.insert(n);
    }
    t.rows.push_back(r);
  }
  for (const Row& r : t.rows) {
    for (const std::string& target : r.targets) t.by_target[target] = &r;
    t.by_folder[r.folder].push_back(&r);
  }
  return t;
}

// CMake's own view of the build: node labels and direct dependency edges (cmake --graphviz).
struct Graph {
  std::map<std::string, std::string> shape;  // label -> graphviz shape
  std::map<std::string, std::set<std::string>> edges;
};

Graph ReadGraph() {
  const fs::path dir = fs::temp_directory_path() /
                       ("trajlib-layout-" + std::to_string(static_cast<long>(::getpid())));
  fs::create_directories(dir);
  const fs::path dot = dir / "trajlib.dot";
  const std::string command = std::string("\"") + TRAJLIB_CMAKE_COMMAND +
                              "\" \"--graphviz=" + dot.string() + "\" \"" + TRAJLIB_BUILD_DIR +
                              "\" > \"" + (dir / "cmake.log").string() + "\" 2>&1";
  const int rc = std::system(command.c_str());
  Graph g;
  if (rc != 0) {
    ADD_FAILURE() << "`" << command << "` failed:\n" << ReadFile(dir / "cmake.log");
    fs::remove_all(dir);
    return g;
  }
  std::map<std::string, std::string> label_of;  // node id -> label
  static const std::regex kNode(R"re(^\s*"(node\d+)" \[ label = "([^"]*)", shape = (\w+) \];)re");
  static const std::regex kEdge(R"re(^\s*"(node\d+)" -> "(node\d+)")re");
  std::ifstream in(dot);
  std::string line;
  std::smatch m;
  std::vector<std::pair<std::string, std::string>> raw;
  while (std::getline(in, line)) {
    if (std::regex_search(line, m, kNode)) {
      label_of[m[1]] = m[2];
      g.shape[m[2]] = m[3];
    } else if (std::regex_search(line, m, kEdge)) {
      raw.emplace_back(m[1], m[2]);
    }
  }
  for (const auto& [from, to] : raw) g.edges[label_of[from]].insert(label_of[to]);
  fs::remove_all(dir);
  return g;
}

// A target this project defines: an executable or static library CMake did not import (imported
// ones are named Pkg::name), or the generated DDS types.
bool IsOwnTarget(const Graph& g, const std::string& label) {
  const auto it = g.shape.find(label);
  if (it == g.shape.end()) return false;  // a node line the reader did not understand
  const std::string& shape = it->second;
  if (label.find("::") != std::string::npos || label.find('/') != std::string::npos) return false;
  if (label.rfind("trajlib", 0) == 0) return true;
  return shape == "egg" || shape == "octagon";
}

bool IsTestProgram(const std::string& target) {
  return target.size() > 6 && target.compare(target.size() - 6, 6, "_tests") == 0;
}

class LayoutTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    table_lines_ = new std::vector<std::string>(TableLines(ReadFile(Source(kTablePath))));
    table_ = new Table(ParseTable(*table_lines_));
  }
  static void TearDownTestSuite() {
    delete table_lines_;
    delete table_;
    delete graph_;
  }
  /// CMake's graph of the build, read on first use: only the tests that need it run CMake on the
  /// build tree (`ctest` runs each test in a process of its own; tests/layout/CMakeLists.txt
  /// keeps them from running CMake at the same time).
  static const Graph& BuildGraph() {
    if (graph_ == nullptr) graph_ = new Graph(ReadGraph());
    return *graph_;
  }
  static fs::path Source(const std::string& relative) {
    return fs::path(TRAJLIB_SOURCE_DIR) / relative;
  }

  static std::vector<std::string>* table_lines_;
  static Table* table_;
  static Graph* graph_;
};

std::vector<std::string>* LayoutTest::table_lines_ = nullptr;
Table* LayoutTest::table_ = nullptr;
Graph* LayoutTest::graph_ = nullptr;

TEST_F(LayoutTest, TheReadmeShowsTheAllowedTable) {
  ASSERT_GT(table_lines_->size(), 2u) << kTablePath << " holds no table headed " << kHeader;
  const std::vector<std::string> readme = TableLines(ReadFile(Source("README.md")));
  EXPECT_EQ(readme, *table_lines_)
      << "README.md's table headed `" << kHeader << "` differs from " << kTablePath;
}

TEST_F(LayoutTest, EveryTargetIsARowAndEveryRowATarget) {
  ASSERT_FALSE(BuildGraph().shape.empty());
  for (const auto& [label, shape] : BuildGraph().shape) {
    if (!IsOwnTarget(BuildGraph(), label) || IsTestProgram(label)) continue;
    EXPECT_TRUE(table_->by_target.count(label))
        << "target " << label << " is not in " << kTablePath;
  }
  for (const auto& [target, row] : table_->by_target) {
    if (target.find('*') != std::string::npos) continue;  // a pattern: test programs
    // A target of an optional library is absent from a build without that library.
    const bool optional = std::any_of(row->allowed.begin(), row->allowed.end(),
                                      [](const std::string& n) { return IsOptionalExternal(n); });
    if (optional && !BuildGraph().shape.count(target)) continue;
    EXPECT_TRUE(BuildGraph().shape.count(target))
        << kTablePath << " names " << target << ", which CMake does not define";
  }
}

TEST_F(LayoutTest, EveryLinkDependencyIsAllowed) {
  for (const auto& [from, tos] : BuildGraph().edges) {
    if (!BuildGraph().shape.count(from) || !IsOwnTarget(BuildGraph(), from) || IsTestProgram(from))
      continue;
    const auto row = table_->by_target.find(from);
    if (row == table_->by_target.end()) continue;  // reported by the test above
    if (row->second->any) continue;
    for (const std::string& to : tos) {
      std::string name = to;
      if (!IsOwnTarget(BuildGraph(), to)) {
        name = ExternalOfNode(to);
        if (name.empty()) {
          ADD_FAILURE() << from << " links " << to
                        << ", an external library the layout check does not know: name it in "
                           "kExternals (tests/layout/dependency_check_test.cc)";
          continue;
        }
      }
      EXPECT_TRUE(row->second->allowed.count(name))
          << from << " links " << to << " (" << name << "), which its row in " << kTablePath
          << " does not allow";
    }
  }
}

TEST_F(LayoutTest, EveryIncludeIsAllowed) {
  static const std::regex kInclude(R"re(^\s*#\s*include\s*([<"])([^">]+)[">])re");
  const std::vector<std::string> roots = {"idl",     "storage", "server",
                                          "drivers", "clients", "tests"};
  size_t files = 0;
  for (const std::string& root : roots) {
    for (const auto& entry : fs::recursive_directory_iterator(Source(root))) {
      const fs::path& p = entry.path();
      const std::string ext = p.extension().string();
      if (!entry.is_regular_file() || (ext != ".h" && ext != ".cc")) continue;
      ++files;
      const std::string rel = fs::relative(p, TRAJLIB_SOURCE_DIR).string();
      const std::string folder = fs::path(rel).parent_path().string();
      const std::string stem = p.stem().string();
      const bool test_source = stem.size() > 5 && stem.compare(stem.size() - 5, 5, "_test") == 0;
      const std::vector<const Row*>* rows = table_->RowsOf(folder);
      if (rows == nullptr) {
        ADD_FAILURE() << rel << ": its folder " << folder << " has no row in " << kTablePath;
        continue;
      }
      bool any = test_source;
      std::set<std::string> own;      // the folder's targets
      std::set<std::string> allowed;  // and what they may depend on
      for (const Row* r : *rows) {
        any = any || r->any;
        own.insert(r->targets.begin(), r->targets.end());
        allowed.insert(r->allowed.begin(), r->allowed.end());
      }
      if (any) continue;
      // Headers of trajlib targets are reached through the targets a folder may depend on (a
      // header of trajlib_records, say, is part of every target's interface); external headers
      // only where the folder's own rows name the library, so that OMPL's, MuJoCo's and PCL's
      // headers stay in the few folders that link them.
      const std::set<std::string> reachable = table_->Closure(allowed);
      std::ifstream in(p);
      std::string line;
      int line_no = 0;
      std::smatch m;
      while (std::getline(in, line)) {
        ++line_no;
        if (!std::regex_search(line, m, kInclude)) continue;
        const std::string header = m[2];
        const std::string where = rel + ":" + std::to_string(line_no) + ": #include " +
                                  std::string(m[1]) + header + (m[1] == "<" ? ">" : "\"");
        std::vector<std::string> owners;
        if (m[1] == "<") {
          const std::string e = ExternalOfInclude(header);
          if (e.empty()) continue;  // the standard library or the system
          // The heavy libraries' headers stay in .cc files: a header that includes one makes
          // every includer compile it (and depend on it).
          const bool heavy = e == "OMPL" || e == "MuJoCo" || e == "PCL" || e == "FCL";
          EXPECT_FALSE(heavy && ext == ".h")
              << where << ": " << e << "'s headers belong in .cc files, not in a header";
          owners = {e};
        } else if (header == "records.pb.h") {
          owners = {"trajlib_records"};
        } else if (header == "trajlib.h") {
          owners = {"trajlib_dds_types"};
        } else if (header == "trajlibPubSubTypes.h") {  // fastddsgen's, in the build tree
          owners = {"trajlib_fastdds_types"};
        } else {
          if (!fs::exists(Source(header))) {
            ADD_FAILURE() << where << ": no such file in the repository";
            continue;
          }
          const std::string hf = fs::path(header).parent_path().string();
          const std::vector<const Row*>* hr = table_->RowsOf(hf);
          if (hr == nullptr) {
            ADD_FAILURE() << where << ": folder " << hf << " has no row in " << kTablePath;
            continue;
          }
          for (const Row* r : *hr) {
            owners.insert(owners.end(), r->targets.begin(), r->targets.end());
          }
        }
        const bool ok = std::any_of(owners.begin(), owners.end(), [&](const std::string& o) {
          return own.count(o) || allowed.count(o) || reachable.count(o);
        });
        std::string names;
        for (const std::string& o : owners) names += (names.empty() ? "" : ", ") + o;
        EXPECT_TRUE(ok) << where << " belongs to " << names << ", which the row of " << folder
                        << " in " << kTablePath << " does not allow";
      }
    }
  }
  EXPECT_GT(files, 100u) << "the source tree was not found under " << TRAJLIB_SOURCE_DIR;
}

TEST_F(LayoutTest, TheServerLinksNoMuJoCoAndNoPcl) {
  ASSERT_TRUE(BuildGraph().shape.count("trajlib-server"));
  std::set<std::string> seen;
  std::vector<std::string> todo = {"trajlib-server"};
  while (!todo.empty()) {
    const std::string t = todo.back();
    todo.pop_back();
    if (!seen.insert(t).second) continue;
    const auto it = BuildGraph().edges.find(t);
    if (it != BuildGraph().edges.end())
      todo.insert(todo.end(), it->second.begin(), it->second.end());
  }
  for (const std::string& t : seen) {
    const std::string e = ExternalOfNode(t);
    EXPECT_NE(e, "MuJoCo") << "trajlib-server links " << t;
    EXPECT_NE(e, "PCL") << "trajlib-server links " << t;
  }
}

}  // namespace
