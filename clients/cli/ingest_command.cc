// motiondb ingest: uploads motion files (directories walked recursively) to
// the server, skipping content it already stores.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "clients/cli/client.h"
#include "clients/cli/command_util.h"
#include "clients/cli/commands.h"
#include "clients/cli/fit_flags.h"
#include "clients/cli/json_output.h"
#include "clients/cli/motion_names.h"
#include "clients/cli/motion_summary.h"
#include "core/base/text.h"
#include "core/io/body_part_map.h"
#include "core/io/content_hash.h"
#include "core/io/motion_io.h"

namespace motiondb {
namespace cli {

namespace {

namespace fs = std::filesystem;

// Extensions `ingest` picks up when walking a directory (an .amc goes with
// its ASF skeleton in the upload header). A file named explicitly on the
// command line is sent whatever its extension.
// CSV/TSV are left out: directories hold other tables (labels.csv,
// reconstructions).
const char* const kMotionExtensions[] = {"bvh", "amc", "c3d", "trc"};

constexpr size_t kChunkBytes = 64 * 1024;

bool IsMotionExtension(const std::string& path) {
  const std::string ext = LowerExtension(path);
  for (const char* known : kMotionExtensions) {
    if (ext == known) return true;
  }
  return false;
}

// --- flags ------------------------------------------------------------------

struct IngestFlags {
  std::vector<std::string> paths;
  int jobs = 2;
  std::string label;
  std::string name;
  std::string names = "stem";
  std::string format = "auto";
  std::string body_parts;
  std::string asf;
  bool no_resume = false;
  FitFlags fit;
  bool json = false;
  ClientFlags client;
  CLI::Option* name_option = nullptr;
  CLI::Option* names_option = nullptr;
  CLI::Option* body_parts_option = nullptr;
  CLI::Option* asf_option = nullptr;
};

void AddIngestFlags(CLI::App* app, IngestFlags* f) {
  SetUpCommand(
      app, "ingest",
      "ingest PATH... [--jobs N] [--label TEXT] [--asf FILE]\n"
      "           [--name NAME | --names stem|path] [--no-resume] [--json]\n"
      "           [--oscillators N] [--satellites M] [--basis KIND] "
      "[--centers KIND]\n"
      "           [--segments none|auto|F1,...]\n"
      "           [--server HOST:PORT] [--token TOKEN]",
      "Uploads motion files (directories are walked recursively for .bvh, "
      ".amc, .c3d\nand .trc files); the server fits and stores each one. An "
      ".amc is sent with its\nASF skeleton: --asf, else the subject's .asf "
      "beside it (10_01.amc -> 10.asf),\nelse the only .asf there. Before "
      "uploading a file its content hash is checked\nwith the server "
      "(FindContent), so unchanged content is skipped without being\nsent "
      "again and an interrupted run can simply be repeated. A failing file "
      "is\nreported on stderr and the others continue; exit 1 if any failed. "
      "On a terminal\na progress bar is drawn on stderr. Long takes are cut "
      "where the motion\nchanges (--segments auto, the default), each "
      "segment at the size AICc picks\nunless --oscillators/--satellites "
      "are given.\nA motion is named by its file name without the extension "
      "(--names stem);\n--names path names it by its path below the folder "
      "given (sub/dir/NAME),\nand adds the extension where two files of the "
      "run would share a name\n(NAME.amc, NAME.c3d). Content already stored "
      "is skipped under its stored name.");
  app->add_option("PATH...", f->paths, "motion files or directories")
      ->type_name("");
  app->add_option("--jobs", f->jobs, "files uploaded in parallel (default 2)")
      ->type_name("N")
      ->transform(IntRange(1, 256));
  app->add_option("--label", f->label, "label stored with every motion")
      ->type_name("TEXT");
  f->name_option =
      app->add_option("--name", f->name,
                      "motion name (single file only, not with --names; "
                      "default: file name without extension)")
          ->type_name("NAME");
  f->names_option =
      app->add_option("--names", f->names,
                      "how motions are named: stem (default; the file name "
                      "without extension) or path (the path below the "
                      "folder given, '/' between folders, plus .EXT where "
                      "two files would share a name)")
          ->type_name("stem|path");
  app->add_option("--format", f->format,
                  "input format (default: from the file extension)")
      ->type_name("FORMAT");
  f->body_parts_option =
      app->add_option("--body-parts", f->body_parts,
                      "body-part map file sent with every upload (lines "
                      "'left_arm: LELB LWR*'; see core/io/body_part_map.h)")
          ->type_name("MAP");
  f->asf_option =
      app->add_option("--asf", f->asf,
                      "skeleton of every .amc (default: the subject's .asf "
                      "beside it)")
          ->type_name("FILE");
  app->add_flag("--no-resume", f->no_resume,
                "upload every file without asking the server for its "
                "content hash first")
      ->disable_flag_override();
  AddFitFlags(app, &f->fit);
  app->add_flag("--json", f->json, "print one JSON summary object at the end")
      ->disable_flag_override();
  AddClientFlags(app, &f->client);
}

// --- one file ---------------------------------------------------------------

struct IngestItem {
  std::string path;
  std::string name;  // sent as header.name (--names path); "": the server's
                     // default, the file stem (or --name)
  // Result.
  enum class Outcome { kIngested, kSkipped, kFailed } outcome =
      Outcome::kFailed;
  bool uploaded = false;  // false: skipped on the content-hash check alone
  std::string motion;
  std::string message;
  int64_t bytes = 0;
  int frames = 0;
  int segments = 0;
  double mpjpe_mm = 0.0;
  double fit_seconds = 0.0;
};

const char* OutcomeName(IngestItem::Outcome o) {
  switch (o) {
    case IngestItem::Outcome::kIngested: return "ingested";
    case IngestItem::Outcome::kSkipped: return "skipped";
    case IngestItem::Outcome::kFailed: return "failed";
  }
  return "failed";
}

std::string RpcMessage(const grpc::Status& status) {
  return std::string(GrpcCodeName(status.error_code())) + ": " +
         status.error_message();
}

void FillFromMotion(const v1::MotionInfo& m, IngestItem* item) {
  item->motion = m.name();
  item->frames = m.frames();
  item->segments = SegmentCount(m);
  item->mpjpe_mm = m.mpjpe_mm();
}

// What every upload shares, and whether the server answers FindContent.
struct IngestPlan {
  v1::IngestHeader header;
  std::string asf_override;  // --asf: the skeleton of every AMC
  bool resume = true;        // ask FindContent before uploading
  NameMode name_mode = NameMode::kStem;
  std::string exists_hint;  // appended to an ALREADY_EXISTS message
  std::atomic<bool> find_content_supported{true};
};

// Reads the item's file into *bytes and fills *header for it (with an
// AMC's skeleton); false with item->message set when a file cannot be read.
bool ReadUpload(const IngestPlan& plan, IngestItem* item,
                v1::IngestHeader* header, std::string* bytes) {
  Status st = ReadFileBytes(item->path, bytes);
  if (!st.ok()) {
    item->message = st.message();
    return false;
  }
  item->bytes = static_cast<int64_t>(bytes->size());
  *header = plan.header;
  if (!item->name.empty()) header->set_name(item->name);
  header->set_file_name(fs::path(item->path).filename().string());
  header->set_total_bytes(static_cast<int64_t>(bytes->size()));
  const std::string format =
      header->format().empty() || header->format() == "auto"
          ? LowerExtension(item->path)
          : header->format();
  if (format != "amc") return true;
  std::string asf_path = plan.asf_override;
  if (asf_path.empty()) {
    st = FindAsfForAmc(item->path, &asf_path);
    if (!st.ok()) {
      item->message = st.message();
      return false;
    }
  }
  std::string asf;
  st = ReadFileBytes(asf_path, &asf);
  if (!st.ok()) {
    item->message = st.message();
    return false;
  }
  header->set_asf(std::move(asf));
  header->set_asf_file_name(fs::path(asf_path).filename().string());
  return true;
}

// Asks FindContent for the upload's content hashes, SHA-256 and legacy (see
// FindContentRequest in proto/motiondb.proto). Returns true when the item
// is finished without an upload: skipped as already stored, or failed.
bool FinishedByContentHash(const Client& client, IngestPlan* plan,
                           const v1::IngestHeader& header,
                           const std::string& bytes, IngestItem* item) {
  if (plan->resume && plan->find_content_supported.load()) {
    v1::FindContentRequest find;
    find.add_content_hashes(UploadContentHash(bytes, header.asf()));
    // Content stored before schema version 5 is known by its legacy hash.
    find.add_content_hashes(LegacyUploadContentHash(bytes, header.asf()));
    v1::FindContentReply found;
    grpc::ClientContext ctx;
    client.Prepare(&ctx);
    grpc::Status status = client.stub()->FindContent(&ctx, find, &found);
    if (status.error_code() == grpc::StatusCode::UNIMPLEMENTED) {
      plan->find_content_supported.store(false);  // older server: upload all
    } else if (!status.ok()) {
      item->message = RpcMessage(status);
      return true;
    } else if (found.motions_size() == 2 &&
               (!found.motions(0).empty() || !found.motions(1).empty())) {
      v1::GetMotionRequest get;
      get.set_motion(found.motions(0).empty() ? found.motions(1) : found.motions(0));
      v1::MotionInfo info;
      grpc::ClientContext get_ctx;
      client.Prepare(&get_ctx);
      status = client.stub()->GetMotion(&get_ctx, get, &info);
      if (status.ok()) {
        item->outcome = IngestItem::Outcome::kSkipped;
        FillFromMotion(info, item);
        return true;
      }
      // Deleted in between: upload after all.
    }
  }
  return false;
}

// Streams the header and the bytes in chunks; records the server's answer.
// An ALREADY_EXISTS answer gets `exists_hint` appended.
void Upload(const Client& client, v1::IngestHeader header,
            const std::string& bytes, const std::string& exists_hint,
            IngestItem* item) {
  grpc::ClientContext ctx;
  client.Prepare(&ctx);
  v1::IngestReply reply;
  std::unique_ptr<grpc::ClientWriter<v1::IngestRequest>> writer(
      client.stub()->Ingest(&ctx, &reply));
  v1::IngestRequest req;
  *req.mutable_header() = std::move(header);
  bool ok = writer->Write(req);
  for (size_t off = 0; ok && off < bytes.size(); off += kChunkBytes) {
    v1::IngestRequest chunk;
    chunk.set_chunk(bytes.data() + off, std::min(kChunkBytes, bytes.size() - off));
    ok = writer->Write(chunk);
  }
  writer->WritesDone();
  grpc::Status status = writer->Finish();
  item->uploaded = true;
  if (!status.ok()) {
    item->message = RpcMessage(status);
    if (status.error_code() == grpc::StatusCode::ALREADY_EXISTS) {
      item->message += exists_hint;
    }
    return;
  }
  item->outcome = reply.skipped() ? IngestItem::Outcome::kSkipped
                                  : IngestItem::Outcome::kIngested;
  FillFromMotion(reply.motion(), item);
  item->fit_seconds = reply.fit_seconds();
}

// Uploads one file unless the server already stores its content.
void IngestOne(const Client& client, IngestPlan* plan, IngestItem* item) {
  v1::IngestHeader header;
  std::string bytes;
  if (!ReadUpload(*plan, item, &header, &bytes)) return;
  if (FinishedByContentHash(client, plan, header, bytes, item)) return;
  Upload(client, std::move(header), bytes, plan->exists_hint, item);
}

// --- run --------------------------------------------------------------------

// The shared upload header and options from the flags; returns -1 to
// continue, else the exit code after reporting a usage error.
int BuildPlan(const IngestFlags& f, IngestPlan* plan) {
  v1::IngestHeader& header = plan->header;
  header.set_label(f.label);
  header.set_name(f.name);
  header.set_format(f.format);
  std::string error;
  if (!FitSettingsFromFlags(f.fit, header.mutable_fit(), &error)) {
    return UsageError("ingest", error);
  }
  plan->resume = !f.no_resume;
  if (!ParseNameMode(f.names, &plan->name_mode)) {
    return UsageError("ingest", "--names: unknown naming '" + f.names +
                                    "' (expected stem or path)");
  }
  if (f.name_option->count() > 0 && f.names_option->count() > 0) {
    return UsageError("ingest",
                      "--name and --names cannot be combined (--name names "
                      "the one file given)");
  }
  if (plan->name_mode == NameMode::kStem && f.name_option->count() == 0) {
    plan->exists_hint =
        "; ingest --names path names motions by their path, with the "
        "extension where two files share a stem";
  }
  if (f.body_parts_option->count() > 0) {
    // Sent as text (the server never opens files); checked here first so a
    // bad map fails before any upload.
    std::string map_text;
    BodyPartMap map;
    Status st = ReadFileBytes(f.body_parts, &map_text);
    if (st.ok()) st = ParseBodyPartMap(map_text, f.body_parts, &map);
    if (!st.ok()) return UsageError("ingest", "--body-parts: " + st.message());
    header.set_body_part_map(map_text);
  }
  if (f.asf_option->count() > 0) {
    plan->asf_override = f.asf;
    std::error_code ec;
    if (plan->asf_override.empty() ||
        !fs::is_regular_file(plan->asf_override, ec)) {
      return UsageError("ingest", "--asf: '" + plan->asf_override +
                                      "' is not a readable file");
    }
  }
  return -1;
}

// Collects files: explicit files as given, directories walked for known
// motion extensions (each file with the directory as its root), each file
// once, directory contents sorted. Returns -1 to continue, else the exit
// code after reporting the bad PATH.
int CollectFiles(const std::vector<std::string>& paths,
                 std::vector<IngestFile>* files) {
  std::set<std::string> seen;
  auto add = [&](const std::string& p, const std::string& root) {
    std::error_code ec;
    fs::path canon = fs::weakly_canonical(p, ec);
    const std::string key = ec ? p : canon.string();
    if (seen.insert(key).second) files->push_back({p, root});
  };
  for (const std::string& p : paths) {
    std::error_code ec;
    const fs::file_status st = fs::status(p, ec);
    if (ec || !fs::exists(st)) {
      return UsageError("ingest", p + ": no such file or directory");
    }
    if (!fs::is_directory(st)) {
      add(p, "");
      continue;
    }
    std::vector<std::string> found;
    fs::recursive_directory_iterator it(
        p, fs::directory_options::follow_directory_symlink, ec);
    for (; !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
      std::error_code fec;
      if (it->is_regular_file(fec) && IsMotionExtension(it->path().string())) {
        found.push_back(it->path().string());
      }
    }
    if (ec) {
      return UsageError("ingest",
                        p + ": cannot read directory: " + ec.message());
    }
    std::sort(found.begin(), found.end());
    for (const std::string& f : found) add(f, p);
  }
  return -1;
}

// One-line progress on a terminal's stderr, redrawn in place.
class ProgressBar {
 public:
  ProgressBar(bool enabled, size_t total) : enabled_(enabled), total_(total) {}
  // Call with the output mutex held.
  void Clear() {
    if (enabled_ && drawn_) std::cerr << "\r\033[K" << std::flush;
    drawn_ = false;
  }
  void Draw(size_t done, int ingested, int skipped, int failed,
            int64_t bytes, double seconds) {
    if (!enabled_) return;
    constexpr int kWidth = 30;
    const int filled =
        total_ == 0 ? kWidth : static_cast<int>(kWidth * done / total_);
    std::string bar(static_cast<size_t>(filled), '#');
    bar.resize(kWidth, '.');
    const double mb_s = seconds > 0 ? bytes / 1e6 / seconds : 0.0;
    std::cerr << "\r\033[K[" << bar << "] " << done << "/" << total_
              << "  ingested " << ingested << ", skipped " << skipped
              << ", failed " << failed << "  " << Fixed(mb_s, 1) << " MB/s "
              << Fixed(seconds, 1) << " s" << std::flush;
    drawn_ = true;
  }

 private:
  bool enabled_;
  size_t total_;
  bool drawn_ = false;
};

// A failure on stderr, else (without --json) the item's line on stdout.
void PrintItem(const IngestItem& item, bool json) {
  if (item.outcome == IngestItem::Outcome::kFailed) {
    // Core messages already start with the path.
    const bool named = item.message.rfind(item.path + ":", 0) == 0;
    std::cerr << "motiondb ingest: " << (named ? "" : item.path + ": ")
              << item.message << "\n";
    return;
  }
  if (json) return;
  std::cout << OutcomeName(item.outcome) << " " << item.motion << ": "
            << item.frames << " frames, " << item.segments
            << (item.segments == 1 ? " segment" : " segments") << ", mpjpe "
            << Fixed(item.mpjpe_mm, 2) << " mm";
  if (item.outcome == IngestItem::Outcome::kIngested) {
    std::cout << ", fit " << Fixed(item.fit_seconds, 3) << " s";
  } else if (!item.uploaded) {
    std::cout << ", already stored, not uploaded";
  }
  std::cout << " (" << item.path << ")\n" << std::flush;
}

// Ingests every item on up to `jobs` threads, printing each as it ends.
void IngestAll(const Client& client, IngestPlan* plan, int jobs, bool json,
               std::chrono::steady_clock::time_point t0,
               std::vector<IngestItem>* items) {
  std::atomic<size_t> next{0};
  std::mutex out_mu;
  ProgressBar progress(isatty(STDERR_FILENO) != 0, items->size());
  size_t done = 0;
  int counts[3] = {0, 0, 0};  // by Outcome
  int64_t bytes_done = 0;
  auto worker = [&]() {
    while (true) {
      const size_t i = next.fetch_add(1);
      if (i >= items->size()) return;
      IngestItem& item = (*items)[i];
      IngestOne(client, plan, &item);
      std::lock_guard<std::mutex> lock(out_mu);
      progress.Clear();
      ++done;
      if (item.uploaded) bytes_done += item.bytes;
      ++counts[static_cast<int>(item.outcome)];
      PrintItem(item, json);
      progress.Draw(done, counts[0], counts[1], counts[2], bytes_done,
                    std::chrono::duration<double>(
                        std::chrono::steady_clock::now() - t0)
                        .count());
    }
  };
  const int nthreads = static_cast<int>(std::min<size_t>(
      static_cast<size_t>(jobs), std::max<size_t>(items->size(), 1)));
  std::vector<std::thread> threads;
  for (int t = 0; t < nthreads; ++t) threads.emplace_back(worker);
  for (std::thread& t : threads) t.join();
  progress.Clear();
}

// --- print ------------------------------------------------------------------

void PrintIngestJson(const std::vector<IngestItem>& items, const int counts[3],
                     double seconds) {
  Json files = Json::array();
  for (const IngestItem& item : items) {
    Json f;
    f["path"] = item.path;
    f["status"] = OutcomeName(item.outcome);
    if (item.outcome == IngestItem::Outcome::kFailed) {
      f["error"] = item.message;
    } else {
      f["motion"] = item.motion;
      f["frames"] = item.frames;
      f["segments"] = item.segments;
      f["mpjpe_mm"] = item.mpjpe_mm;
      f["uploaded"] = item.uploaded;
      if (item.outcome == IngestItem::Outcome::kIngested) {
        f["fit_seconds"] = item.fit_seconds;
      }
    }
    files.push_back(std::move(f));
  }
  Json out;
  out["ingested"] = counts[0];
  out["skipped"] = counts[1];
  out["failed"] = counts[2];
  out["seconds"] = seconds;
  out["files"] = std::move(files);
  PrintJson(out);
}

}  // namespace

int RunIngest(const Args& args) {
  CLI::App app;
  IngestFlags flags;
  AddIngestFlags(&app, &flags);
  int rc = ParseCommand(&app, args);
  if (rc >= 0) return rc;
  IngestPlan plan;
  rc = BuildPlan(flags, &plan);
  if (rc >= 0) return rc;
  if (flags.paths.empty()) return UsageError("ingest", "missing PATH argument");
  std::vector<IngestFile> files;
  rc = CollectFiles(flags.paths, &files);
  if (rc >= 0) return rc;
  if (flags.name_option->count() > 0 && files.size() != 1) {
    return UsageError("ingest", "--name needs exactly one file, got " +
                                    std::to_string(files.size()));
  }
  std::vector<IngestItem> items(files.size());
  std::vector<std::string> names;
  if (plan.name_mode == NameMode::kPath) {
    Status st = MotionNamesFor(files, plan.name_mode, &names);
    if (!st.ok()) return UsageError("ingest", st.message());
  }
  for (size_t i = 0; i < files.size(); ++i) {
    items[i].path = files[i].path;
    if (!names.empty()) items[i].name = names[i];
  }
  std::unique_ptr<Client> client = Connect("ingest", flags.client, &rc);
  if (client == nullptr) return rc;

  const auto t0 = std::chrono::steady_clock::now();
  IngestAll(*client, &plan, flags.jobs, flags.json, t0, &items);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  int counts[3] = {0, 0, 0};  // ingested, skipped, failed
  for (const IngestItem& item : items) ++counts[static_cast<int>(item.outcome)];
  if (flags.json) {
    PrintIngestJson(items, counts, seconds);
  } else {
    if (files.empty()) std::cerr << "motiondb ingest: no motion files found\n";
    std::cout << "ingested " << counts[0] << ", skipped " << counts[1]
              << ", failed " << counts[2] << " in " << Fixed(seconds, 2)
              << " s\n";
  }
  return counts[2] > 0 ? kExitRuntime : kExitOk;
}

}  // namespace cli
}  // namespace motiondb
