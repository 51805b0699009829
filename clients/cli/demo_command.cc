// `trajlib demo add` (see demo_command.h).
#include "clients/cli/demo_command.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "clients/cli/library_file.h"
#include "clients/common/client.h"
#include "clients/common/json_output.h"
#include "clients/common/progress.h"
#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/recording_csv.h"
#include "drivers/dog/segmentation.h"
#include "idl/plural.h"

namespace trajlib::cli {
namespace {

using json = nlohmann::json;

/// The store's bound on a note (storage/store.h kMaxNoteBytes), checked before sending.
constexpr size_t kMaxNoteBytes = 1024;

struct DemoAddArgs {
  std::string file;
  std::string terrain;
  std::string library;
  std::string note;
  bool whole = false;
  CLI::App* add_cmd = nullptr;
  // Read by prepare.
  records::Recording record;
  int touchdowns = 0;
};

/// Reads and checks the file, and makes the record to send.
Status ReadDemo(DemoAddArgs* a) {
  if (!IsValidUtf8(a->note)) return Status::InvalidArgument("--note is not valid UTF-8");
  if (a->note.size() > kMaxNoteBytes) {
    return Status::InvalidArgument("--note has " + std::to_string(a->note.size()) +
                                   " bytes; at most " + std::to_string(kMaxNoteBytes));
  }
  if (a->note.find_first_of("\r\n") != std::string::npos) {
    return Status::InvalidArgument("--note holds a line break; a note is one line");
  }
  std::ifstream in(a->file, std::ios::binary);
  if (!in) return Status::Io(a->file + ": cannot read");
  client::Progress& progress = client::Progress::OnStderr();
  progress.Tick("reading " + a->file);
  StatusOr<dog::Recording> read = dog::ReadRecordingCsv(in, a->file);
  progress.EndTick();
  TRAJLIB_ASSIGN_OR_RETURN(dog::Recording recording, std::move(read));
  if (!a->note.empty()) recording.note = a->note;
  if (recording.note.size() > kMaxNoteBytes) {
    return Status::InvalidArgument(a->file + ": its note has " +
                                   std::to_string(recording.note.size()) + " bytes; at most " +
                                   std::to_string(kMaxNoteBytes));
  }
  const std::string name = SanitizedUtf8(std::filesystem::path(a->file).filename().string(), 128);
  // The server segments it again; a recording without a touchdown is refused before sending.
  dog::SegmentOptions options;
  options.whole = a->whole;
  StatusOr<dog::Segmentation> cut = dog::Segment(recording, name, options);
  if (!cut.ok()) return cut.status().WithContext(a->file);
  a->touchdowns = cut->touchdowns;
  a->record = dog::RecordingToRecord(recording, name);
  return Status::Ok();
}

Status RunDemoAdd(client::Client& client, const DemoAddArgs& a, bool as_json) {
  client::Progress& progress = client::Progress::OnStderr();
  progress.Tick("sending " + Plural(a.record.rows().t_size(), "row") + " of " + a.file + " to '" +
                a.library + "'");
  StatusOr<client::DemonstrationResult> sent =
      client.AddDemonstration(a.library, a.terrain, a.record, a.whole);
  progress.EndTick();
  TRAJLIB_ASSIGN_OR_RETURN(const client::DemonstrationResult r, std::move(sent));
  const records::DemonstrationAdded& d = r.added;
  if (as_json) {
    json segments = json::array();
    for (uint64_t s : d.segments()) segments.push_back(client::SegmentJson(s));
    client::PrintJson(json{{"library", a.library},
                           {"terrain", a.terrain},
                           {"file", a.file},
                           {"trajectory", client::IdJson(d.trajectory())},
                           {"steps", d.segments_size()},
                           {"touchdowns", d.touchdowns()},
                           {"segments", segments},
                           {"rows", d.rows()},
                           {"lead_in_rows", d.lead_in_rows()},
                           {"tail_rows", d.tail_rows()},
                           {"created", d.created()},
                           {"version", r.version}});
  } else {
    const std::string created = d.created() ? " (new, on terrain " + a.terrain + ")" : "";
    std::printf("added %s (%s) of %s to %s%s: trajectory %llu, version %llu\n",
                Plural(d.segments_size(), "step").c_str(),
                Plural(d.touchdowns(), "touchdown").c_str(), a.file.c_str(), a.library.c_str(),
                created.c_str(), static_cast<unsigned long long>(d.trajectory()),
                static_cast<unsigned long long>(r.version));
  }
  return Status::Ok();
}

}  // namespace

Command DemoCommand(CLI::App& app) {
  auto args = std::make_shared<DemoAddArgs>();
  Command c;
  c.app = app.add_subcommand("demo", "LittleDog demonstrations: `demo add`");
  c.app->require_subcommand(1);
  CLI::App* add = c.app->add_subcommand(
      "add",
      "send a demonstration recording (the CSV of `trajlib-dog demo`) to the server, which cuts "
      "it into steps at touchdowns and stores them in a behaviour library");
  args->add_cmd = add;
  add->add_option("FILE", args->file, "the recording, CSV")->required()->check(CLI::ExistingFile);
  add->add_option("--terrain", args->terrain, "the terrain it was recorded on, in the store")
      ->required();
  add->add_option("--library", args->library,
                  "the behaviour library (created when it does not exist)")
      ->required();
  add->add_option("--note", args->note,
                  "note stored with its steps, e.g. who demonstrated (default: the file's)");
  add->add_flag("--whole", args->whole, "keep the recording as one behaviour, not cut into steps");
  c.prepare = [args] { return ReadDemo(args.get()); };
  c.run = [args](client::Client& client, bool as_json) {
    return RunDemoAdd(client, *args, as_json);
  };
  return c;
}

}  // namespace trajlib::cli
