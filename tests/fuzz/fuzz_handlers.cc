// FuzzHandlers: request samples built from fuzz bytes, handed to the server's handlers.
//
// The sample is what Cyclone's deserialiser gives the server's RpcServer: every bounded string
// at most its bound and NUL-terminated, every sequence within its bound (the DDS type's bounds,
// idl/trajlib.idl). Each field is read off the input in order (FuzzInput); payloads take the
// rest of it. An input holds up to kMaxRequests requests separated by kNextRequest, handed to the
// handlers in order, so that a request meets what the ones before it stored (a terrain imported,
// then planned on; a growth's work, then a batch naming its request id). The handlers run on one
// store in a temporary directory (in /dev/shm when there is one) that holds a maze library
// `maze`, a maze library `board` with a small layout (for growth), a terrain `flat` and a dog step
// library `steps` on it and the default transfer basis; after an input one of whose requests may
// have changed the store was answered OK, the store is put back as it was (a copy of the
// fixture's file), so that every input starts from the same state. Plans are kept short (1 ms per
// plan; a request's longer limit is cut to that), so that each input is answered quickly; the
// planners' code paths are the same.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/terrain_record.h"
#include "idl/dds/entity.h"
#include "idl/dds/payload.h"
#include "records.pb.h"
#include "server/service/services.h"
#include "storage/sqlite_store.h"
#include "tests/fuzz/fuzz_entries.h"
#include "tests/fuzz/fuzz_input.h"

namespace trajlib::fuzz {
namespace {

namespace fs = std::filesystem;
using dds::Sample;

// What separates the requests of one input (tests/fuzz/dict/handlers.dict has it), and the most
// requests an input holds (the rest of a longer one is not read).
constexpr std::string_view kNextRequest("\xfe\xedNEXT\xfe\xed", 8);
constexpr int kMaxRequests = 4;

constexpr double kPlanTimeS = 0.001;
// A whole growth request's limit: two plans (a request may ask for 1,001).
constexpr double kGrowthTimeS = 0.002;

// A small maze layout: a board with one wall and one hole, for growth requests to plan in (its
// grids, built by the first growth request after a reset, are most of such a request's time).
constexpr char kBoardJson[] = R"({"name": "fuzz-board", "units": "m",
  "board": {"width": 0.1, "height": 0.075}, "ball_radius": 0.00635, "wall_radius": 0.0025,
  "walls": [[0.025, 0.0375, 0.075, 0.0375]], "holes": [[0.075, 0.058, 0.0075]],
  "start": [0.01, 0.065], "goal": {"center": [0.09, 0.01], "radius": 0.008}})";

// A plan's time limit as the request gives it, cut to kPlanTimeS when finite and longer (a
// non-finite or negative limit goes through as it came, for the handler to refuse).
double ShortLimit(double t) { return std::isfinite(t) && t > kPlanTimeS ? kPlanTimeS : t; }

void Die(const char* what, const Status& status) {
  std::fprintf(stderr, "fuzz-handlers: %s: %s\n", what, status.ToString().c_str());
  std::abort();
}

template <typename Seq>
void AssignBytes(Seq& seq, std::string_view bytes) {
  dds::AssignSequence(seq, reinterpret_cast<const uint8_t*>(bytes.data()),
                      static_cast<uint32_t>(bytes.size()));
}
template <typename Seq, typename T>
void AssignValues(Seq& seq, const std::vector<T>& v) {
  dds::AssignSequence(seq, v.data(), static_cast<uint32_t>(v.size()));
}

// The store, the registry and the handlers, and the fixture's file to put the store back from.
class World {
 public:
  World() {
    // The handlers log every mutation and refusal; an input a microsecond needs no log line.
    // TRAJLIB_FUZZ_LOG=1 keeps them, to read what an input (a crash's, say) did.
    if (std::getenv("TRAJLIB_FUZZ_LOG") == nullptr) spdlog::set_level(spdlog::level::off);
    std::error_code ec;
    const fs::path base =
        fs::is_directory("/dev/shm", ec) ? fs::path("/dev/shm") : fs::temp_directory_path();
    dir_ = base / ("trajlib-fuzz-handlers-" + std::to_string(::getpid()));
    fs::remove_all(dir_, ec);
    fs::create_directories(dir_);
    options_.footstep.default_footstep_time_s = kPlanTimeS;
    options_.grow.default_plan_time_s = kPlanTimeS;
    options_.grow.max_growth_request_s = kGrowthTimeS;
    options_.grow.workers = 1;
    options_.transfer.gap_time_s = kPlanTimeS;
    options_.transfer.gap_threads = 1;
    options_.transfer.basis_spacing = 0.1;  // the fixture's basis: fewer training features
    Open();
    MakeFixture();
    Close();
    fs::copy_file(Db(), dir_ / "fixture.db", fs::copy_options::overwrite_existing);
    Open();
  }
  ~World() {
    Close();
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  service::Services& services() { return *services_; }

  /// Puts the store back as the fixture left it.
  void Reset() {
    Close();
    std::error_code ec;
    fs::remove(Db().string() + "-wal", ec);
    fs::remove(Db().string() + "-shm", ec);
    fs::copy_file(dir_ / "fixture.db", Db(), fs::copy_options::overwrite_existing);
    Open();
  }

 private:
  fs::path Db() const { return dir_ / "store.db"; }

  void Open() {
    registry_ = std::make_unique<service::LibraryRegistry>();
    StatusOr<std::unique_ptr<storage::Store>> s = storage::OpenSqliteStore(Db().string());
    if (!s.ok()) Die("cannot open the store", s.status());
    store_ = std::move(s).value();
    services_ = std::make_unique<service::Services>(store_.get(), registry_.get(), options_);
    services_->LoadAll();
  }
  void Close() {
    services_.reset();
    store_.reset();
    registry_.reset();
  }

  void MakeFixture() {
    // A maze library of 5 trajectories of 10 pairs along x.
    records::LibraryFile file;
    file.mutable_library()->set_robot(records::ROBOT_MAZE);
    for (int k = 0; k < 5; ++k) {
      records::Trajectory* t = file.add_trajectories();
      t->set_state_dim(4);
      t->set_action_dim(2);
      for (int i = 0; i < 10; ++i) {
        for (double v : {0.01 * i, 0.01 * k, 0.0, 0.0}) t->add_states(v);
        for (double v : {0.001 * i, 0.001 * k}) t->add_actions(v);
      }
    }
    {
      Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
      Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
      req->op = trajlib_LibraryImport;
      dds::CopyString(req->name, "maze");
      req->robot = trajlib_RobotMaze;
      AssignBytes(req->payload, file.SerializeAsString());
      services_->library().Handle(*req, rep.get());
      Check(rep->status, rep->error, "the fixture's maze library");
    }
    {
      Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
      Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
      req->op = trajlib_LibraryCreate;
      dds::CopyString(req->name, "board");
      req->robot = trajlib_RobotMaze;
      records::Library layout;
      layout.set_environment(kBoardJson);
      AssignBytes(req->payload, layout.SerializeAsString());
      services_->library().Handle(*req, rep.get());
      Check(rep->status, rep->error, "the fixture's board library");
    }
    {  // 1.2 m x 0.6 m of flat ground at 2 cm (the foothold features of a finer one are most of
       // the time of a footstep request after a reset).
      Sample<trajlib_TerrainRequest> req(&trajlib_TerrainRequest_desc);
      Sample<trajlib_TerrainReply> rep(&trajlib_TerrainReply_desc);
      req->op = trajlib_TerrainImport;
      dds::CopyString(req->name, "flat");
      const dog::Heightmap map(0.0, -0.3, 0.02, 61, 31, 0.0);
      AssignBytes(req->payload, dog::TerrainToRecord(map, "flat", "fuzz").SerializeAsString());
      services_->terrain().Handle(*req, rep.get());
      Check(rep->status, rep->error, "the fixture's terrain");
    }
    {
      Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
      Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
      req->op = trajlib_LibraryCreate;
      dds::CopyString(req->name, "steps");
      req->robot = trajlib_RobotDog;
      dds::CopyString(req->kind, "step");
      dds::CopyString(req->environment_id, "flat");
      services_->library().Handle(*req, rep.get());
      Check(rep->status, rep->error, "the fixture's step library");
    }
    {  // The default transfer basis, so that no transfer fits one.
      Sample<trajlib_TransferRequest> req(&trajlib_TransferRequest_desc);
      Sample<trajlib_TransferReply> rep(&trajlib_TransferReply_desc);
      req->op = trajlib_TransferOpBasis;
      services_->transfer().Handle(*req, rep.get());
      Check(rep->status, rep->error, "the fixture's transfer basis");
    }
  }
  template <size_t N>
  static void Check(int32_t status, const char (&error)[N], const char* what) {
    if (status != trajlib_StatusOk) {
      Die(what, Status::Internal(std::string(dds::ViewString(error))));
    }
  }

  fs::path dir_;
  service::HandlerOptions options_;
  std::unique_ptr<service::LibraryRegistry> registry_;
  std::unique_ptr<storage::Store> store_;
  std::unique_ptr<service::Services> services_;
};

// Each returns whether the store may have changed (a mutation answered OK).

bool Policy(World& w, FuzzInput& in) {
  Sample<trajlib_PolicyRequest> req(&trajlib_PolicyRequest_desc);
  Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
  req->client_id = in.U64();
  dds::CopyString(req->library, in.String(64));
  AssignValues(req->state, in.Doubles(64));
  w.services().policy().Handle(*req, rep.get());
  return false;
}

bool Library(World& w, FuzzInput& in) {
  Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
  Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
  req->client_id = in.U64();
  req->request_id = in.U64();
  req->op = static_cast<int8_t>(in.Byte());
  dds::CopyString(req->name, in.String(64));
  req->robot = static_cast<int8_t>(in.Byte());
  dds::CopyString(req->kind, in.String(32));
  dds::CopyString(req->environment_id, in.String(128));
  dds::CopyString(req->description, in.String(256));
  AssignValues(req->weights, in.Doubles(64));
  req->group_size = in.Byte();
  req->replace = in.Bool();
  req->whole = in.Bool();
  AssignBytes(req->payload, in.Rest());
  w.services().library().Handle(*req, rep.get());
  const bool reads = req->op == trajlib_LibraryList || req->op == trajlib_LibraryGet ||
                     req->op == trajlib_LibraryExport || req->op == trajlib_LibraryTrajectories;
  return rep->status == trajlib_StatusOk && !reads;
}

bool Trajectories(World& w, FuzzInput& in) {
  Sample<trajlib_AddTrajectoriesRequest> req(&trajlib_AddTrajectoriesRequest_desc);
  Sample<trajlib_AddTrajectoriesReply> rep(&trajlib_AddTrajectoriesReply_desc);
  req->client_id = in.U64();
  req->request_id = in.U64();
  dds::CopyString(req->library, in.String(64));
  AssignBytes(req->trajectories, in.Rest());
  w.services().trajectories().Handle(*req, rep.get());
  return rep->status == trajlib_StatusOk;
}

bool Feedback(World& w, FuzzInput& in) {
  Sample<trajlib_FeedbackRequest> req(&trajlib_FeedbackRequest_desc);
  Sample<trajlib_FeedbackReply> rep(&trajlib_FeedbackReply_desc);
  req->client_id = in.U64();
  req->request_id = in.U64();
  dds::CopyString(req->library, in.String(64));
  AssignValues(req->segments, in.U64s(255));
  req->outcome = static_cast<int8_t>(in.Byte());
  req->discount_step = in.Double();
  AssignValues(req->observations, in.Doubles(255));
  AssignValues(req->state, in.Doubles(64));
  w.services().feedback().Handle(*req, rep.get());
  return rep->status == trajlib_StatusOk;
}

bool Grow(World& w, FuzzInput& in) {
  Sample<trajlib_GrowRequest> req(&trajlib_GrowRequest_desc);
  Sample<trajlib_GrowReply> rep(&trajlib_GrowReply_desc);
  req->client_id = in.U64();
  req->request_id = in.U64();
  dds::CopyString(req->library, in.String(64));
  req->mode = static_cast<int8_t>(in.Byte());
  AssignValues(req->states, in.Doubles(64));
  req->extra = in.U32();
  req->seed = in.U64();
  req->time_limit_s = ShortLimit(in.Double());
  req->model_update = in.Bool();
  w.services().grow().Handle(*req, rep.get());
  // A refusal opens nothing; a growth that failed while planned leaves its finished work item,
  // as on a server (a later input with the same ids is answered from it).
  return rep->status == trajlib_StatusOk;
}

bool Footstep(World& w, FuzzInput& in) {
  Sample<trajlib_FootstepRequest> req(&trajlib_FootstepRequest_desc);
  Sample<trajlib_FootstepReply> rep(&trajlib_FootstepReply_desc);
  req->client_id = in.U64();
  req->request_id = in.U64();
  dds::CopyString(req->library, in.String(64));
  AssignValues(req->start, in.Doubles(12));
  req->goal_x = in.Double();
  req->goal_y = in.Double();
  req->goal_radius = in.Double();
  req->first_leg = static_cast<int8_t>(in.Byte());
  req->time_limit_s = ShortLimit(in.Double());
  req->max_slope = in.Double();
  req->add = in.Bool();
  w.services().footstep().Handle(*req, rep.get());
  return rep->status == trajlib_StatusOk && req->add;
}

bool Terrain(World& w, FuzzInput& in) {
  Sample<trajlib_TerrainRequest> req(&trajlib_TerrainRequest_desc);
  Sample<trajlib_TerrainReply> rep(&trajlib_TerrainReply_desc);
  req->client_id = in.U64();
  req->request_id = in.U64();
  req->op = static_cast<int8_t>(in.Byte());
  dds::CopyString(req->name, in.String(64));
  req->replace = in.Bool();
  AssignBytes(req->payload, in.Rest());
  w.services().terrain().Handle(*req, rep.get());
  const bool reads = req->op == trajlib_TerrainList || req->op == trajlib_TerrainGet;
  return rep->status == trajlib_StatusOk && !reads;
}

bool Transfer(World& w, FuzzInput& in) {
  Sample<trajlib_TransferRequest> req(&trajlib_TransferRequest_desc);
  Sample<trajlib_TransferReply> rep(&trajlib_TransferReply_desc);
  req->client_id = in.U64();
  req->request_id = in.U64();
  req->op = static_cast<int8_t>(in.Byte());
  dds::CopyString(req->name, in.String(64));
  dds::CopyString(req->library, in.String(64));
  dds::CopyString(req->terrain, in.String(64));
  dds::CopyString(req->names, in.String(4160));
  req->replace = in.Bool();
  req->start_x = in.Double();
  req->start_y = in.Double();
  req->start_yaw = in.Double();
  req->goal_x = in.Double();
  req->goal_y = in.Double();
  req->algorithm = static_cast<int8_t>(in.Byte());
  AssignBytes(req->spec, in.Rest());
  w.services().transfer().Handle(*req, rep.get());
  return rep->status == trajlib_StatusOk;
}

bool TransferControl(World& w, FuzzInput& in) {
  Sample<trajlib_TransferControlRequest> req(&trajlib_TransferControlRequest_desc);
  Sample<trajlib_TransferControlReply> rep(&trajlib_TransferControlReply_desc);
  req->client_id = in.U64();
  req->request_id = in.U64();
  req->op = static_cast<int8_t>(in.Byte());
  req->transfer_request_id = in.U64();
  w.services().transfer_control().Handle(*req, rep.get());
  return false;
}

// One request of an input; whether the store may have changed.
bool Request(World& w, std::string_view bytes) {
  FuzzInput in(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  // Bytes 0..247 pick the services as before the grow service joined (the corpus keeps its
  // meaning), 248..255 the grow service.
  const uint8_t service = in.Byte();
  if (service >= 248) return Grow(w, in);
  switch (service % 8) {
    case 0:
      return Policy(w, in);
    case 1:
      return Library(w, in);
    case 2:
      return Trajectories(w, in);
    case 3:
      return Feedback(w, in);
    case 4:
      return Footstep(w, in);
    case 5:
      return Terrain(w, in);
    case 6:
      return Transfer(w, in);
    default:
      return TransferControl(w, in);
  }
}

}  // namespace

int FuzzHandlers(const uint8_t* data, size_t size) {
  static World* world = new World();  // lives as long as the process (its files: ~World)
  static const struct Cleanup {
    ~Cleanup() { delete world; }
  } cleanup;
  std::string_view rest(reinterpret_cast<const char*>(data), size);
  bool changed = false;
  for (int k = 0; k < kMaxRequests; ++k) {
    const size_t next = rest.find(kNextRequest);
    changed = Request(*world, rest.substr(0, next)) || changed;
    if (next == std::string_view::npos) break;
    rest.remove_prefix(next + kNextRequest.size());
  }
  if (changed) world->Reset();
  return 0;
}

}  // namespace trajlib::fuzz
