// ingest, query, reconstruct, list, info, delete, stats: commands that talk
// to a motiondb-server over gRPC.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "clients/cli/client.h"
#include "clients/cli/command_util.h"
#include "clients/cli/commands.h"
#include "clients/cli/flags.h"
#include "clients/cli/json.h"
#include "clients/cli/position_output.h"
#include "core/base/text.h"
#include "core/io/body_part_map.h"
#include "core/io/content_hash.h"
#include "core/model/fit.h"
#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "motiondb.grpc.pb.h"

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

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}


bool IsMotionExtension(const std::string& path) {
  const std::string ext = LowerExtension(path);
  for (const char* known : kMotionExtensions) {
    if (ext == known) return true;
  }
  return false;
}

// Per-part JSON object / table column order: the six names, then any other
// key the server sent (sorted).
std::vector<std::string> PartOrder(
    const google::protobuf::Map<std::string, double>& parts) {
  std::vector<std::string> order;
  for (int p = 0; p < kNumBodyParts; ++p) {
    if (parts.count(BodyPartName(p)) != 0) order.push_back(BodyPartName(p));
  }
  std::vector<std::string> extra;
  for (const auto& kv : parts) {
    int part = 0;
    if (!ParseBodyPart(kv.first, &part)) extra.push_back(kv.first);
  }
  std::sort(extra.begin(), extra.end());
  order.insert(order.end(), extra.begin(), extra.end());
  return order;
}

// ListMotions entries carry counts but no segment or point lists.
int SegmentCount(const v1::MotionInfo& m) {
  return std::max(m.segment_count(), m.segments_size());
}
int PointCount(const v1::MotionInfo& m) {
  return std::max(m.point_count(), m.point_names_size());
}

void WriteMotionSummaryJson(const v1::MotionInfo& m, bool detail,
                            JsonWriter* w) {
  w->BeginObject();
  w->KeyString("name", m.name());
  w->KeyString("label", m.label());
  w->KeyString("source_file", m.source_file());
  w->KeyString("source_format", m.source_format());
  w->KeyString("content_hash", m.content_hash());
  w->KeyDouble("fps", m.fps());
  w->KeyInt("frames", m.frames());
  w->KeyDouble("duration_s", m.fps() > 0 ? m.frames() / m.fps() : 0.0);
  w->KeyInt("points", PointCount(m));
  w->KeyString("basis", m.basis());
  w->KeyInt("oscillators", m.oscillators());
  w->KeyInt("satellites", m.satellites());
  w->KeyInt("segments", SegmentCount(m));
  w->KeyDouble("relative_error", m.relative_error());
  w->KeyDouble("mpjpe_mm", m.mpjpe_mm());
  w->KeyInt("created_unix", m.created_unix());
  w->KeyString("segmentation", m.segmentation());
  w->KeyBool("has_source", m.has_source());
  if (detail) {
    w->Key("point_names").BeginArray();
    for (const std::string& n : m.point_names()) w->String(n);
    w->EndArray();
    w->Key("body_parts").BeginObject();
    for (int p = 0; p < kNumBodyParts; ++p) {
      w->Key(BodyPartName(p)).BeginArray();
      auto it = m.body_parts().find(BodyPartName(p));
      if (it != m.body_parts().end()) {
        for (const std::string& n : it->second.names()) w->String(n);
      }
      w->EndArray();
    }
    w->EndObject();
    w->Key("segment_list").BeginArray();
    for (const v1::SegmentInfo& s : m.segments()) {
      w->BeginObject();
      w->KeyInt("index", s.index());
      w->KeyInt("start", s.start());
      w->KeyInt("end", s.end());
      w->KeyDouble("start_s", s.start_s());
      w->KeyDouble("end_s", s.end_s());
      w->KeyInt("oscillators", s.oscillators());
      w->KeyInt("satellites", s.satellites());
      w->Key("frequencies_hz").BeginArray();
      for (double f : s.frequencies_hz()) w->Double(f);
      w->EndArray();
      w->KeyDouble("relative_error", s.relative_error());
      w->KeyDouble("rmse_mm", s.rmse_mm());
      w->KeyDouble("mpjpe_mm", s.mpjpe_mm());
      w->EndObject();
    }
    w->EndArray();
  }
  w->EndObject();
}

// Pads or truncates nothing: left-aligns `s` in a column of `width`.
std::string Pad(const std::string& s, size_t width) {
  return s.size() >= width ? s + " " : s + std::string(width - s.size(), ' ');
}

// --- ingest -----------------------------------------------------------------

struct IngestItem {
  std::string path;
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
  std::atomic<bool> find_content_supported{true};
};

// Uploads one file unless the server already stores its content: reads it
// (and an AMC's skeleton), asks FindContent for its content hash (the
// server's: see FindContentRequest in proto/motiondb.proto), then streams a
// header and the bytes in chunks.
void IngestOne(const Client& client, IngestPlan* plan, IngestItem* item) {
  std::string bytes;
  Status st = ReadFileBytes(item->path, &bytes);
  if (!st.ok()) {
    item->message = st.message();
    return;
  }
  item->bytes = static_cast<int64_t>(bytes.size());
  v1::IngestHeader header = plan->header;
  header.set_file_name(fs::path(item->path).filename().string());
  header.set_total_bytes(static_cast<int64_t>(bytes.size()));
  const std::string format =
      header.format().empty() || header.format() == "auto"
          ? LowerExtension(item->path)
          : header.format();
  if (format == "amc") {
    std::string asf_path = plan->asf_override;
    if (asf_path.empty()) {
      st = FindAsfForAmc(item->path, &asf_path);
      if (!st.ok()) {
        item->message = st.message();
        return;
      }
    }
    std::string asf;
    st = ReadFileBytes(asf_path, &asf);
    if (!st.ok()) {
      item->message = st.message();
      return;
    }
    header.set_asf(std::move(asf));
    header.set_asf_file_name(fs::path(asf_path).filename().string());
  }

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
      return;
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
        return;
      }
      // Deleted in between: upload after all.
    }
  }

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
    return;
  }
  item->outcome = reply.skipped() ? IngestItem::Outcome::kSkipped
                                  : IngestItem::Outcome::kIngested;
  FillFromMotion(reply.motion(), item);
  item->fit_seconds = reply.fit_seconds();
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

}  // namespace

int RunIngest(const Args& args) {
  FlagParser flags(
      "ingest",
      "ingest PATH... [--jobs N] [--label TEXT] [--name NAME] [--asf FILE]\n"
      "           [--no-resume] [--json]\n"
      "           [--oscillators N] [--satellites M] [--basis KIND] "
      "[--segments none|auto|F1,...]\n"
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
      "are given.");
  flags.AllowPositional("PATH...", "motion files or directories");
  flags.AddValue("--jobs", "N", "files uploaded in parallel (default 2)");
  flags.AddValue("--label", "TEXT", "label stored with every motion");
  flags.AddValue("--name", "NAME",
                 "motion name (single file only; default: file name without "
                 "extension)");
  flags.AddValue("--format", "FORMAT",
                 "input format (default: from the file extension)");
  flags.AddValue("--body-parts", "MAP",
                 "body-part map file sent with every upload (lines "
                 "'left_arm: LELB LWR*'; see core/io/body_part_map.h)");
  flags.AddValue("--asf", "FILE",
                 "skeleton of every .amc (default: the subject's .asf beside "
                 "it)");
  flags.AddBool("--no-resume",
                "upload every file without asking the server for its content "
                "hash first");
  AddFitFlags(&flags);
  flags.AddBool("--json", "print one JSON summary object at the end");
  AddClientFlags(&flags);
  int rc = ParseFlags(&flags, args);
  if (rc >= 0) return rc;

  std::string error;
  long long jobs = 2;
  if (flags.Has("--jobs") &&
      !ParseIntFlag("--jobs", flags.Get("--jobs"), 1, 256, &jobs, &error)) {
    return UsageError("ingest", error);
  }
  IngestPlan plan;
  v1::IngestHeader& header = plan.header;
  header.set_label(flags.Get("--label"));
  header.set_name(flags.Get("--name"));
  header.set_format(flags.Get("--format", "auto"));
  if (!FitSettingsFromFlags(flags, header.mutable_fit(), &error)) {
    return UsageError("ingest", error);
  }
  plan.resume = !flags.Has("--no-resume");
  if (flags.Has("--body-parts")) {
    // Sent as text (the server never opens files); checked here first so a
    // bad map fails before any upload.
    const std::string map_path = flags.Get("--body-parts");
    std::string map_text;
    BodyPartMap map;
    Status st = ReadFileBytes(map_path, &map_text);
    if (st.ok()) st = ParseBodyPartMap(map_text, map_path, &map);
    if (!st.ok()) return UsageError("ingest", "--body-parts: " + st.message());
    header.set_body_part_map(map_text);
  }
  if (flags.Has("--asf")) {
    plan.asf_override = flags.Get("--asf");
    std::error_code ec;
    if (plan.asf_override.empty() || !fs::is_regular_file(plan.asf_override, ec)) {
      return UsageError("ingest", "--asf: '" + plan.asf_override +
                                      "' is not a readable file (argument " +
                                      std::to_string(flags.Position("--asf")) +
                                      ")");
    }
  }
  if (flags.positional().empty()) {
    return UsageError("ingest", "missing PATH argument");
  }

  // Collect files: explicit files as given, directories walked for known
  // motion extensions, each file once, directory contents sorted.
  std::vector<std::string> files;
  std::set<std::string> seen;
  auto add = [&](const std::string& p) {
    std::error_code ec;
    fs::path canon = fs::weakly_canonical(p, ec);
    const std::string key = ec ? p : canon.string();
    if (seen.insert(key).second) files.push_back(p);
  };
  for (size_t i = 0; i < flags.positional().size(); ++i) {
    const std::string& p = flags.positional()[i];
    const int pos = flags.positional_positions()[i];
    std::error_code ec;
    const fs::file_status st = fs::status(p, ec);
    if (ec || !fs::exists(st)) {
      return UsageError("ingest", p + ": no such file or directory (argument " +
                                      std::to_string(pos) + ")");
    }
    if (fs::is_directory(st)) {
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
        return UsageError("ingest", p + ": cannot read directory: " +
                                        ec.message() + " (argument " +
                                        std::to_string(pos) + ")");
      }
      std::sort(found.begin(), found.end());
      for (const std::string& f : found) add(f);
    } else {
      add(p);
    }
  }
  if (flags.Has("--name") && files.size() != 1) {
    return UsageError("ingest", "--name needs exactly one file, got " +
                                    std::to_string(files.size()) +
                                    " (argument " +
                                    std::to_string(flags.Position("--name")) +
                                    ")");
  }
  std::unique_ptr<Client> client = Connect(flags, &rc);
  if (client == nullptr) return rc;

  const bool json = flags.Has("--json");
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<IngestItem> items(files.size());
  for (size_t i = 0; i < files.size(); ++i) items[i].path = files[i];
  std::atomic<size_t> next{0};
  std::mutex out_mu;
  ProgressBar progress(isatty(STDERR_FILENO) != 0, items.size());
  size_t done = 0;
  int n_ingested = 0, n_skipped = 0, n_failed = 0;
  int64_t bytes_done = 0;
  auto worker = [&]() {
    while (true) {
      const size_t i = next.fetch_add(1);
      if (i >= items.size()) return;
      IngestItem& item = items[i];
      IngestOne(*client, &plan, &item);
      std::lock_guard<std::mutex> lock(out_mu);
      progress.Clear();
      ++done;
      if (item.uploaded) bytes_done += item.bytes;
      switch (item.outcome) {
        case IngestItem::Outcome::kIngested: ++n_ingested; break;
        case IngestItem::Outcome::kSkipped: ++n_skipped; break;
        case IngestItem::Outcome::kFailed: ++n_failed; break;
      }
      if (item.outcome == IngestItem::Outcome::kFailed) {
        // Core messages already start with the path.
        const bool named = item.message.rfind(item.path + ":", 0) == 0;
        std::cerr << "motiondb ingest: " << (named ? "" : item.path + ": ")
                  << item.message << "\n";
      } else if (!json) {
        std::cout << OutcomeName(item.outcome) << " " << item.motion << ": "
                  << item.frames << " frames, " << item.segments
                  << (item.segments == 1 ? " segment" : " segments")
                  << ", mpjpe " << Fixed(item.mpjpe_mm, 2) << " mm";
        if (item.outcome == IngestItem::Outcome::kIngested) {
          std::cout << ", fit " << Fixed(item.fit_seconds, 3) << " s";
        } else if (!item.uploaded) {
          std::cout << ", already stored, not uploaded";
        }
        std::cout << " (" << item.path << ")\n" << std::flush;
      }
      progress.Draw(done, n_ingested, n_skipped, n_failed, bytes_done,
                    std::chrono::duration<double>(
                        std::chrono::steady_clock::now() - t0)
                        .count());
    }
  };
  const int nthreads =
      static_cast<int>(std::min<size_t>(static_cast<size_t>(jobs),
                                        std::max<size_t>(items.size(), 1)));
  std::vector<std::thread> threads;
  for (int t = 0; t < nthreads; ++t) threads.emplace_back(worker);
  for (std::thread& t : threads) t.join();
  progress.Clear();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();

  int ingested = 0, skipped = 0, failed = 0;
  for (const IngestItem& item : items) {
    switch (item.outcome) {
      case IngestItem::Outcome::kIngested: ++ingested; break;
      case IngestItem::Outcome::kSkipped: ++skipped; break;
      case IngestItem::Outcome::kFailed: ++failed; break;
    }
  }
  if (json) {
    JsonWriter w;
    w.BeginObject();
    w.KeyInt("ingested", ingested);
    w.KeyInt("skipped", skipped);
    w.KeyInt("failed", failed);
    w.KeyDouble("seconds", seconds);
    w.Key("files").BeginArray();
    for (const IngestItem& item : items) {
      w.BeginObject();
      w.KeyString("path", item.path);
      w.KeyString("status", OutcomeName(item.outcome));
      if (item.outcome == IngestItem::Outcome::kFailed) {
        w.KeyString("error", item.message);
      } else {
        w.KeyString("motion", item.motion);
        w.KeyInt("frames", item.frames);
        w.KeyInt("segments", item.segments);
        w.KeyDouble("mpjpe_mm", item.mpjpe_mm);
        w.KeyBool("uploaded", item.uploaded);
        if (item.outcome == IngestItem::Outcome::kIngested) {
          w.KeyDouble("fit_seconds", item.fit_seconds);
        }
      }
      w.EndObject();
    }
    w.EndArray();
    w.EndObject();
    std::cout << w.str() << "\n";
  } else {
    if (files.empty()) {
      std::cerr << "motiondb ingest: no motion files found\n";
    }
    std::cout << "ingested " << ingested << ", skipped " << skipped
              << ", failed " << failed << " in " << Fixed(seconds, 2)
              << " s\n";
  }
  return failed > 0 ? kExitRuntime : kExitOk;
}

// --- query ------------------------------------------------------------------

int RunQuery(const Args& args) {
  FlagParser flags(
      "query",
      "query (--motion NAME [--segment I] | --file FILE) [-k N]\n"
      "           [--weights part=w,...] [--label L] [--json] "
      "[--server HOST:PORT] [--token TOKEN]",
      "Finds the moments of stored motions most like a stored motion (or one "
      "segment\nof it) or a motion file, and where they are: every hit has "
      "the matched span\n(start, end frames; start_s, end_s seconds) in its "
      "motion, and overlapping\nmatches in one motion are one hit. Queries "
      "must be at least 1 s long.\ndistance = sum over parts of weight x part "
      "distance; parts: head, trunk,\nleft_arm, right_arm, left_leg, right_leg "
      "(weight 1 unless given, 0 ignores\nthe part).");
  flags.AddValue("--motion", "NAME", "query with a stored motion");
  flags.AddValue("--segment", "I", "only segment I of --motion (default: the whole motion)");
  flags.AddValue("--file", "FILE", "query with a motion file");
  flags.AddValue("--format", "FORMAT", "format of --file (default: extension)");
  flags.AddValue("--asf", "FILE",
                 "skeleton of an .amc --file (default: the subject's .asf "
                 "beside it)");
  flags.AddValue("-k", "N", "number of hits (default 10)");
  flags.AddValue("--weights", "part=w,...", "per-body-part weights");
  flags.AddValue("--label", "L", "only hits whose label is L");
  flags.AddValue("--offset", "N", "skip the first N hits (pagination)");
  flags.AddBool("--json", "print one JSON object");
  AddClientFlags(&flags);
  int rc = ParseFlags(&flags, args);
  if (rc >= 0) return rc;

  std::string error;
  v1::QueryRequest req;
  const bool by_motion = flags.Has("--motion");
  const bool by_file = flags.Has("--file");
  if (by_motion == by_file) {
    return UsageError("query",
                      by_motion ? "--motion and --file are exclusive (argument " +
                                      std::to_string(flags.Position("--file")) +
                                      ")"
                                : "one of --motion NAME or --file FILE is "
                                  "required");
  }
  if (flags.Has("--segment") && !by_motion) {
    return UsageError("query", "--segment needs --motion");
  }
  long long n = 0;
  if (flags.Has("-k")) {
    if (!ParseIntFlag("-k", flags.Get("-k"), 1, 10000, &n, &error)) {
      return UsageError("query", error);
    }
    req.set_k(static_cast<int>(n));
  }
  if (flags.Has("--offset")) {
    if (!ParseIntFlag("--offset", flags.Get("--offset"), 0, 1000000000, &n,
                      &error)) {
      return UsageError("query", error);
    }
    req.set_offset(static_cast<int>(n));
  }
  if (flags.Has("--weights")) {
    std::vector<std::string> items;
    if (!ParseNameListFlag("--weights", flags.Get("--weights"), &items,
                           &error)) {
      return UsageError("query", error);
    }
    std::set<int> given;
    int zero = 0;
    for (const std::string& item : items) {
      const size_t eq = item.find('=');
      if (eq == std::string::npos) {
        return UsageError("query", "--weights: '" + item +
                                       "' is not part=weight");
      }
      const std::string part_name = item.substr(0, eq);
      int part = 0;
      if (!ParseBodyPart(part_name, &part)) {
        return UsageError(
            "query", "--weights: unknown body part '" + part_name +
                         "' (expected head, trunk, left_arm, right_arm, "
                         "left_leg or right_leg)");
      }
      if (!given.insert(part).second) {
        return UsageError("query", "--weights: body part '" + part_name +
                                       "' given twice");
      }
      double w = 0;
      if (!ParseDoubleFlag("--weights " + part_name, item.substr(eq + 1), 0.0,
                           1e9, &w, &error)) {
        return UsageError("query", error);
      }
      if (w == 0) ++zero;
      (*req.mutable_weights())[BodyPartName(part)] = w;
    }
    if (zero == kNumBodyParts) {
      return UsageError("query",
                        "--weights: every part has weight 0; nothing to "
                        "compare");
    }
  }
  req.set_label_filter(flags.Get("--label"));
  if (by_motion) {
    req.set_motion(flags.Get("--motion"));
    if (flags.Has("--segment")) {
      if (!ParseIntFlag("--segment", flags.Get("--segment"), 0, 1000000000, &n,
                        &error)) {
        return UsageError("query", error);
      }
      req.set_segment(static_cast<int>(n));
      req.set_has_segment(true);
    } else {
      req.set_segment(-1);
    }
  } else {
    const std::string path = flags.Get("--file");
    v1::ClipUpload* clip = req.mutable_clip();
    Status st = ReadFileBytes(path, clip->mutable_data());
    if (!st.ok()) return UsageError("query", "--file: " + st.message());
    clip->set_file_name(fs::path(path).filename().string());
    clip->set_format(flags.Get("--format", "auto"));
    const std::string format = clip->format() == "auto" ? LowerExtension(path)
                                                        : clip->format();
    if (format == "amc") {
      std::string asf_path = flags.Get("--asf");
      if (asf_path.empty()) {
        st = FindAsfForAmc(path, &asf_path);
        if (!st.ok()) return UsageError("query", "--file: " + st.message());
      }
      st = ReadFileBytes(asf_path, clip->mutable_asf());
      if (!st.ok()) return UsageError("query", "--asf: " + st.message());
    }
  }
  std::unique_ptr<Client> client = Connect(flags, &rc);
  if (client == nullptr) return rc;

  grpc::ClientContext ctx;
  client->Prepare(&ctx);
  v1::QueryReply reply;
  grpc::Status status = client->stub()->Query(&ctx, req, &reply);
  if (!status.ok()) return ReportRpcError(status);

  if (flags.Has("--json")) {
    JsonWriter w;
    w.BeginObject();
    w.Key("hits").BeginArray();
    for (const v1::QueryHit& hit : reply.hits()) {
      w.BeginObject();
      w.KeyString("motion", hit.motion());
      w.KeyInt("segment", hit.segment());
      w.KeyDouble("distance", hit.distance());
      w.KeyString("label", hit.label());
      w.Key("part_distances").BeginObject();
      for (const std::string& part : PartOrder(hit.part_distances())) {
        w.KeyDouble(part, hit.part_distances().at(part));
      }
      w.EndObject();
      w.KeyInt("start", hit.start());
      w.KeyInt("end", hit.end());
      w.KeyDouble("start_s", hit.start_s());
      w.KeyDouble("end_s", hit.end_s());
      w.EndObject();
    }
    w.EndArray();
    w.EndObject();
    std::cout << w.str() << "\n";
    return kExitOk;
  }
  if (reply.hits_size() == 0) {
    std::cout << "no hits\n";
    return kExitOk;
  }
  size_t name_w = 6, label_w = 5;
  for (const v1::QueryHit& hit : reply.hits()) {
    name_w = std::max(name_w, hit.motion().size());
    label_w = std::max(label_w, hit.label().size());
  }
  name_w += 1;
  label_w += 1;
  std::vector<std::string> parts;
  for (int p = 0; p < kNumBodyParts; ++p) parts.push_back(BodyPartName(p));
  std::cout << Pad("rank", 5) << Pad("motion", name_w) << Pad("seg", 4)
            << Pad("span_s", 16) << Pad("distance", 10) << Pad("label", label_w);
  for (const std::string& p : parts) std::cout << Pad(p, 10);
  std::cout << "\n";
  for (int i = 0; i < reply.hits_size(); ++i) {
    const v1::QueryHit& hit = reply.hits(i);
    std::cout << Pad(std::to_string(req.offset() + i + 1), 5)
              << Pad(hit.motion(), name_w)
              << Pad(std::to_string(hit.segment()), 4)
              << Pad(Fixed(hit.start_s(), 2) + "-" + Fixed(hit.end_s(), 2), 16)
              << Pad(Fixed(hit.distance(), 4), 10)
              << Pad(hit.label().empty() ? "-" : hit.label(), label_w);
    for (const std::string& p : parts) {
      auto it = hit.part_distances().find(p);
      std::cout << Pad(it == hit.part_distances().end()
                           ? "-"
                           : Fixed(it->second, 4),
                       10);
    }
    std::cout << "\n";
  }
  return kExitOk;
}

// --- reconstruct ------------------------------------------------------------

int RunReconstruct(const Args& args) {
  FlagParser flags(
      "reconstruct",
      "reconstruct --motion NAME [--segment I] --out FILE.csv|FILE.trc|FILE.c3d\n"
      "           [--server HOST:PORT] [--token TOKEN]",
      "Evaluates a stored motion's network at its original frames and "
      "writes the\npositions (mm) of every stored joint/marker.");
  flags.AddValue("--motion", "NAME", "stored motion");
  flags.AddValue("--segment", "I", "only segment I (default: whole motion)");
  flags.AddValue("--out", "FILE", "output file (.csv, .trc or .c3d)");
  flags.AddValue("--frames-per-chunk", "N", "frames per streamed message");
  AddClientFlags(&flags);
  int rc = ParseFlags(&flags, args);
  if (rc >= 0) return rc;
  if (!flags.Has("--motion")) {
    return UsageError("reconstruct", "--motion NAME is required");
  }
  if (!flags.Has("--out")) {
    return UsageError("reconstruct", "--out FILE is required");
  }
  const std::string out_path = flags.Get("--out");
  Status st = CheckPositionsPath("--out", out_path);
  if (!st.ok()) return ReportStatus("reconstruct", st);
  std::string error;
  long long n = 0;
  v1::ReconstructRequest req;
  req.set_motion(flags.Get("--motion"));
  if (flags.Has("--segment")) {
    if (!ParseIntFlag("--segment", flags.Get("--segment"), 0, 1000000000, &n,
                      &error)) {
      return UsageError("reconstruct", error);
    }
    req.set_segment(static_cast<int>(n));
    req.set_has_segment(true);
  }
  if (flags.Has("--frames-per-chunk")) {
    if (!ParseIntFlag("--frames-per-chunk", flags.Get("--frames-per-chunk"), 1,
                      4096, &n, &error)) {
      return UsageError("reconstruct", error);
    }
    req.set_frames_per_chunk(static_cast<int>(n));
  }
  std::unique_ptr<Client> client = Connect(flags, &rc);
  if (client == nullptr) return rc;

  grpc::ClientContext ctx;
  client->Prepare(&ctx);
  std::unique_ptr<grpc::ClientReader<v1::ReconstructChunk>> reader(
      client->stub()->Reconstruct(&ctx, req));
  v1::ReconstructChunk chunk;
  std::vector<std::string> names;
  double fps = 0.0;
  int total = -1;
  int base = 0;
  int cols = 0;
  int received = 0;
  Eigen::MatrixXd positions;
  std::string protocol_error;
  while (reader->Read(&chunk)) {
    if (total < 0) {
      names.assign(chunk.point_names().begin(), chunk.point_names().end());
      fps = chunk.fps();
      total = chunk.total_frames();
      base = chunk.first_frame();
      cols = 3 * static_cast<int>(names.size());
      if (total < 0 || cols == 0) {
        protocol_error = "first chunk lacks point names or frame count";
        break;
      }
      positions.setConstant(total, cols,
                            std::numeric_limits<double>::quiet_NaN());
    }
    if (chunk.positions_size() % cols != 0) {
      protocol_error = "chunk of " + std::to_string(chunk.positions_size()) +
                       " values is not a whole number of frames";
      break;
    }
    const int rows = chunk.positions_size() / cols;
    const int row0 = chunk.first_frame() - base;
    if (row0 < 0 || row0 + rows > total) {
      protocol_error = "chunk frames [" + std::to_string(chunk.first_frame()) +
                       ", " + std::to_string(chunk.first_frame() + rows) +
                       ") outside the announced range";
      break;
    }
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        positions(row0 + r, c) = chunk.positions(r * cols + c);
      }
    }
    received += rows;
  }
  if (!protocol_error.empty()) {
    ctx.TryCancel();
    reader->Finish();
    std::cerr << "motiondb reconstruct: bad reply from server: "
              << protocol_error << "\n";
    return kExitRuntime;
  }
  grpc::Status status = reader->Finish();
  if (!status.ok()) return ReportRpcError(status);
  if (total < 0 || received != total) {
    std::cerr << "motiondb reconstruct: server sent " << received << " of "
              << std::max(total, 0) << " frames\n";
    return kExitRuntime;
  }
  st = WritePositionsFile(out_path, names, fps, positions);
  if (!st.ok()) {
    std::cerr << "motiondb reconstruct: " << st.message() << "\n";
    return kExitRuntime;
  }
  std::cout << "wrote " << out_path << ": " << total << " frames, "
            << names.size() << " points at " << Fixed(fps, 3) << " fps\n";

  // The stored fit error, so the reconstruction can be judged.
  grpc::ClientContext info_ctx;
  client->Prepare(&info_ctx);
  v1::GetMotionRequest info_req;
  info_req.set_motion(req.motion());
  v1::MotionInfo info;
  status = client->stub()->GetMotion(&info_ctx, info_req, &info);
  if (status.ok()) {
    if (req.has_segment() && req.segment() < info.segments_size()) {
      const v1::SegmentInfo& s = info.segments(req.segment());
      std::cout << "fit error (segment " << req.segment() << "): mpjpe "
                << Fixed(s.mpjpe_mm(), 2) << " mm, rmse "
                << Fixed(s.rmse_mm(), 2) << " mm, relative_error "
                << Fixed(s.relative_error(), 5) << "\n";
    } else {
      std::cout << "fit error: mpjpe " << Fixed(info.mpjpe_mm(), 2)
                << " mm, relative_error " << Fixed(info.relative_error(), 5)
                << "\n";
    }
  }
  return kExitOk;
}

// --- list / info / delete / stats -------------------------------------------

int RunList(const Args& args) {
  FlagParser flags("list",
                   "list [--label L] [--json] [--server HOST:PORT] "
                   "[--token TOKEN]",
                   "Lists the stored motions.");
  flags.AddValue("--label", "L", "only motions whose label is L");
  flags.AddBool("--json", "print one JSON object");
  AddClientFlags(&flags);
  int rc = ParseFlags(&flags, args);
  if (rc >= 0) return rc;
  std::unique_ptr<Client> client = Connect(flags, &rc);
  if (client == nullptr) return rc;
  grpc::ClientContext ctx;
  client->Prepare(&ctx);
  v1::ListMotionsRequest req;
  req.set_label_filter(flags.Get("--label"));
  v1::ListMotionsReply reply;
  grpc::Status status = client->stub()->ListMotions(&ctx, req, &reply);
  if (!status.ok()) return ReportRpcError(status);
  if (flags.Has("--json")) {
    JsonWriter w;
    w.BeginObject();
    w.Key("motions").BeginArray();
    for (const v1::MotionInfo& m : reply.motions()) {
      WriteMotionSummaryJson(m, /*detail=*/false, &w);
    }
    w.EndArray();
    w.EndObject();
    std::cout << w.str() << "\n";
    return kExitOk;
  }
  size_t name_w = 5, label_w = 5;
  for (const v1::MotionInfo& m : reply.motions()) {
    name_w = std::max(name_w, m.name().size());
    label_w = std::max(label_w, m.label().size());
  }
  name_w += 1;
  label_w += 1;
  std::cout << Pad("name", name_w) << Pad("label", label_w) << Pad("frames", 8)
            << Pad("fps", 9) << Pad("points", 7) << Pad("segs", 5)
            << Pad("mpjpe_mm", 10) << "source\n";
  for (const v1::MotionInfo& m : reply.motions()) {
    std::cout << Pad(m.name(), name_w)
              << Pad(m.label().empty() ? "-" : m.label(), label_w)
              << Pad(std::to_string(m.frames()), 8) << Pad(Fixed(m.fps(), 2), 9)
              << Pad(std::to_string(PointCount(m)), 7)
              << Pad(std::to_string(SegmentCount(m)), 5)
              << Pad(Fixed(m.mpjpe_mm(), 2), 10) << m.source_file() << "\n";
  }
  std::cout << reply.motions_size()
            << (reply.motions_size() == 1 ? " motion\n" : " motions\n");
  return kExitOk;
}

int RunInfo(const Args& args) {
  FlagParser flags("info",
                   "info --motion NAME [--json] [--server HOST:PORT] "
                   "[--token TOKEN]",
                   "Shows one stored motion: points, body parts, segments and "
                   "fit errors.");
  flags.AddValue("--motion", "NAME", "stored motion");
  flags.AddBool("--json", "print one JSON object");
  AddClientFlags(&flags);
  int rc = ParseFlags(&flags, args);
  if (rc >= 0) return rc;
  if (!flags.Has("--motion")) {
    return UsageError("info", "--motion NAME is required");
  }
  std::unique_ptr<Client> client = Connect(flags, &rc);
  if (client == nullptr) return rc;
  grpc::ClientContext ctx;
  client->Prepare(&ctx);
  v1::GetMotionRequest req;
  req.set_motion(flags.Get("--motion"));
  v1::MotionInfo m;
  grpc::Status status = client->stub()->GetMotion(&ctx, req, &m);
  if (!status.ok()) return ReportRpcError(status);
  if (flags.Has("--json")) {
    JsonWriter w;
    WriteMotionSummaryJson(m, /*detail=*/true, &w);
    std::cout << w.str() << "\n";
    return kExitOk;
  }
  std::cout << m.name() << " (" << (m.label().empty() ? "no label" : m.label())
            << "): " << m.source_file() << " [" << m.source_format() << "], "
            << m.frames() << " frames at " << Fixed(m.fps(), 3) << " fps, "
            << PointCount(m) << " points, hash " << m.content_hash()
            << "\n";
  std::cout << "fit: " << m.basis() << " basis, "
            << (m.segmentation().empty() ? "stored before segmentation modes"
                                         : "segments " + m.segmentation())
            << (m.has_source() ? ", recording kept" : ", no recording kept")
            << "; mpjpe " << Fixed(m.mpjpe_mm(), 2) << " mm, relative_error "
            << Fixed(m.relative_error(), 5) << "\n";
  for (const v1::SegmentInfo& s : m.segments()) {
    std::cout << "  segment " << s.index() << " [" << s.start() << ", "
              << s.end() << ") " << Fixed(s.start_s(), 2) << "-"
              << Fixed(s.end_s(), 2) << " s, " << s.oscillators() << " x "
              << s.satellites() << ": frequencies";
    for (double f : s.frequencies_hz()) std::cout << " " << Fixed(f, 4);
    std::cout << " Hz, mpjpe " << Fixed(s.mpjpe_mm(), 2) << " mm\n";
  }
  return kExitOk;
}

int RunDelete(const Args& args) {
  FlagParser flags("delete",
                   "delete --motion NAME [--server HOST:PORT] [--token TOKEN]",
                   "Deletes a stored motion and its segments.");
  flags.AddValue("--motion", "NAME", "stored motion");
  AddClientFlags(&flags);
  int rc = ParseFlags(&flags, args);
  if (rc >= 0) return rc;
  if (!flags.Has("--motion")) {
    return UsageError("delete", "--motion NAME is required");
  }
  std::unique_ptr<Client> client = Connect(flags, &rc);
  if (client == nullptr) return rc;
  grpc::ClientContext ctx;
  client->Prepare(&ctx);
  v1::DeleteMotionRequest req;
  req.set_motion(flags.Get("--motion"));
  v1::DeleteMotionReply reply;
  grpc::Status status = client->stub()->DeleteMotion(&ctx, req, &reply);
  if (!status.ok()) return ReportRpcError(status);
  if (!reply.deleted()) {
    return ReportRpcError(grpc::Status(grpc::StatusCode::NOT_FOUND,
                                       "no motion named '" + req.motion() +
                                           "'"));
  }
  std::cout << "deleted " << req.motion() << "\n";
  return kExitOk;
}

int RunStats(const Args& args) {
  FlagParser flags("stats",
                   "stats [--json] [--server HOST:PORT] [--token TOKEN]",
                   "Prints catalog counts, database size and integrity.");
  flags.AddBool("--json", "print one JSON object");
  AddClientFlags(&flags);
  int rc = ParseFlags(&flags, args);
  if (rc >= 0) return rc;
  std::unique_ptr<Client> client = Connect(flags, &rc);
  if (client == nullptr) return rc;
  grpc::ClientContext ctx;
  client->Prepare(&ctx);
  v1::StatsRequest req;
  v1::StatsReply reply;
  grpc::Status status = client->stub()->Stats(&ctx, req, &reply);
  if (!status.ok()) return ReportRpcError(status);
  if (flags.Has("--json")) {
    JsonWriter w;
    w.BeginObject();
    w.KeyInt("motions", reply.motions());
    w.KeyInt("segments", reply.segments());
    w.KeyInt("indexed_segments", reply.indexed_segments());
    w.KeyInt("indexed_windows", reply.indexed_windows());
    w.KeyInt("db_bytes", reply.db_bytes());
    w.KeyString("integrity", reply.integrity());
    w.KeyInt("schema_version", reply.schema_version());
    w.EndObject();
    std::cout << w.str() << "\n";
    return kExitOk;
  }
  std::cout << "motions:          " << reply.motions() << "\n"
            << "segments:         " << reply.segments() << "\n"
            << "indexed segments: " << reply.indexed_segments() << "\n"
            << "indexed windows:  " << reply.indexed_windows() << "\n"
            << "database bytes:   " << reply.db_bytes() << "\n"
            << "integrity:        " << reply.integrity() << "\n"
            << "schema version:   " << reply.schema_version() << "\n";
  return kExitOk;
}

}  // namespace cli
}  // namespace motiondb
