// motiondb query: the moments of stored motions most like a stored motion
// (or one segment of it) or a motion file, with their spans.
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <set>
#include <string>
#include <vector>

#include "clients/cli/client.h"
#include "clients/cli/command_util.h"
#include "clients/cli/commands.h"
#include "clients/cli/json_output.h"
#include "clients/cli/motion_summary.h"
#include "clients/cli/query_common.h"
#include "core/base/motion.h"
#include "core/base/text.h"
#include "core/io/motion_io.h"

namespace motiondb {
namespace cli {

namespace {

namespace fs = std::filesystem;

struct QueryFlags {
  std::string motion;
  int segment = 0;
  std::string file;
  std::string format = "auto";
  std::string asf;
  int k = 0;
  std::string weights;
  std::string label;
  int offset = 0;
  bool json = false;
  bool mirror = false;
  bool tempo_invariant = false;
  std::string batch;
  ClientFlags client;
  CLI::Option* batch_option = nullptr;
  CLI::Option* motion_option = nullptr;
  CLI::Option* segment_option = nullptr;
  CLI::Option* file_option = nullptr;
  CLI::Option* k_option = nullptr;
  CLI::Option* weights_option = nullptr;
  CLI::Option* offset_option = nullptr;
  CLI::Option* mirror_option = nullptr;
  CLI::Option* tempo_option = nullptr;
};

void AddQueryFlags(CLI::App* app, QueryFlags* f) {
  SetUpCommand(
      app, "query",
      "query (--motion NAME [--segment I] | --file FILE) [-k N]\n"
      "           [--weights part=w,...] [--label L] [--mirror] "
      "[--tempo-invariant] [--json]\n"
      "           [--server HOST:PORT] [--token TOKEN]\n"
      "       motiondb query --batch FILE.jsonl [--json] [--server HOST:PORT]",
      "Finds the moments of stored motions most like a stored motion (or one "
      "segment\nof it) or a motion file, and where they are: every hit has "
      "the matched span\n(start, end frames; start_s, end_s seconds) in its "
      "motion, and overlapping\nmatches in one motion are one hit. Queries "
      "must be at least 1 s long.\ndistance = sum over parts of weight x part "
      "distance; parts: head, trunk,\nleft_arm, right_arm, left_leg, right_leg "
      "(weight 1 unless given, 0 ignores\nthe part). --mirror also matches the "
      "left/right mirror image of the query\n(a hit says \"mirrored\"; weights "
      "apply to the stored parts); --tempo-invariant\nignores the absolute "
      "tempo, keeping the parts' rhythms relative to each other.\n--batch: one query object "
      "per line ({\"motion\": NAME, \"segment\": I,\n\"k\": N, \"weights\": "
      "{...}, \"label\": L, \"offset\": N, \"mirror\": B,\n\"tempo_invariant\": B} or {\"file\": PATH, ...}), one JSON\n"
      "line per query: the --json object or {\"error\": {\"code\", \"message\"}}; "
      "exit 1 if any\nquery failed.");
  f->batch_option =
      app->add_option("--batch", f->batch, "run the queries of a JSON-lines file")
          ->type_name("FILE.jsonl");
  f->motion_option =
      app->add_option("--motion", f->motion, "query with a stored motion")
          ->type_name("NAME");
  f->segment_option =
      app->add_option("--segment", f->segment,
                      "only segment I of --motion (default: the whole motion)")
          ->type_name("I")
          ->transform(IntRange(0, 1000000000));
  f->file_option =
      app->add_option("--file", f->file, "query with a motion file")
          ->type_name("FILE");
  app->add_option("--format", f->format,
                  "format of --file (default: extension)")
      ->type_name("FORMAT");
  app->add_option("--asf", f->asf,
                  "skeleton of an .amc --file (default: the subject's .asf "
                  "beside it)")
      ->type_name("FILE");
  f->k_option = app->add_option("-k", f->k, "number of hits (default 10)")
                    ->type_name("N")
                    ->transform(IntRange(1, 10000));
  f->weights_option =
      app->add_option("--weights", f->weights, "per-body-part weights")
          ->type_name("part=w,...");
  app->add_option("--label", f->label, "only hits whose label is L")
      ->type_name("L");
  f->offset_option =
      app->add_option("--offset", f->offset,
                      "skip the first N hits (pagination)")
          ->type_name("N")
          ->transform(IntRange(0, 1000000000));
  f->mirror_option =
      app->add_flag("--mirror", f->mirror, "also match the query's mirror image")
          ->disable_flag_override();
  f->tempo_option =
      app->add_flag("--tempo-invariant", f->tempo_invariant,
                    "ignore the absolute tempo, keep the parts' relative rhythms")
          ->disable_flag_override();
  app->add_flag("--json", f->json, "print one JSON object")
      ->disable_flag_override();
  AddClientFlags(app, &f->client);
}

// --weights part=w,... into req->weights; false with a message naming the
// part on a bad item.
bool ParseWeights(const std::string& text, v1::QueryRequest* req,
                  std::string* error) {
  std::vector<std::string> items;
  if (!ParseNameList("--weights", text, &items, error)) return false;
  std::set<int> given;
  int zero = 0;
  for (const std::string& item : items) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos) {
      *error = "--weights: '" + item + "' is not part=weight";
      return false;
    }
    const std::string part_name = item.substr(0, eq);
    int part = 0;
    if (!ParseBodyPart(part_name, &part)) {
      *error = "--weights: unknown body part '" + part_name +
               "' (expected head, trunk, left_arm, right_arm, left_leg or "
               "right_leg)";
      return false;
    }
    if (!given.insert(part).second) {
      *error = "--weights: body part '" + part_name + "' given twice";
      return false;
    }
    double w = 0;
    if (!ParseNumberValue("--weights " + part_name, item.substr(eq + 1), 0.0,
                          1e9, &w, error)) {
      return false;
    }
    if (w == 0) ++zero;
    (*req->mutable_weights())[BodyPartName(part)] = w;
  }
  if (zero == kNumBodyParts) {
    *error = "--weights: every part has weight 0; nothing to compare";
    return false;
  }
  return true;
}

// The request from the parsed flags; false with a one-line usage message.
bool BuildQueryRequest(const QueryFlags& f, v1::QueryRequest* req,
                       std::string* error) {
  const bool by_motion = f.motion_option->count() > 0;
  const bool by_file = f.file_option->count() > 0;
  if (by_motion == by_file) {
    *error = by_motion ? "--motion and --file are exclusive"
                       : "one of --motion NAME or --file FILE is required";
    return false;
  }
  if (f.segment_option->count() > 0 && !by_motion) {
    *error = "--segment needs --motion";
    return false;
  }
  if (f.k_option->count() > 0) req->set_k(f.k);
  if (f.offset_option->count() > 0) req->set_offset(f.offset);
  if (f.weights_option->count() > 0 && !ParseWeights(f.weights, req, error)) {
    return false;
  }
  req->set_label_filter(f.label);
  req->set_mirror(f.mirror);
  req->set_tempo_invariant(f.tempo_invariant);
  if (!by_motion) {
    return ReadClipUpload("--file", f.file, f.format, f.asf, req->mutable_clip(), error);
  }
  req->set_motion(f.motion);
  if (f.segment_option->count() > 0) {
    req->set_segment(f.segment);
    req->set_has_segment(true);
  } else {
    req->set_segment(-1);
  }
  return true;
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

}  // namespace

// A motion file (and an .amc's skeleton: `asf`, else the subject's .asf
// beside it) as a clip upload; false with a message naming `flag` (the
// file) or "--asf" when a file cannot be read.
bool ReadClipUpload(const std::string& flag, const std::string& path,
                    const std::string& format, const std::string& asf,
                    v1::ClipUpload* clip, std::string* error) {
  Status st = ReadFileBytes(path, clip->mutable_data());
  if (!st.ok()) {
    *error = flag + ": " + st.message();
    return false;
  }
  clip->set_file_name(fs::path(path).filename().string());
  clip->set_format(format);
  const std::string lower = format == "auto" ? LowerExtension(path) : format;
  if (lower != "amc") return true;
  std::string asf_path = asf;
  if (asf_path.empty()) {
    st = FindAsfForAmc(path, &asf_path);
    if (!st.ok()) {
      *error = flag + ": " + st.message();
      return false;
    }
  }
  st = ReadFileBytes(asf_path, clip->mutable_asf());
  if (!st.ok()) {
    *error = "--asf: " + st.message();
    return false;
  }
  return true;
}

Json QueryHitsJson(const v1::QueryReply& reply) {
  Json hits = Json::array();
  for (const v1::QueryHit& hit : reply.hits()) {
    Json parts = Json::object();
    for (const std::string& part : PartOrder(hit.part_distances())) {
      parts[part] = hit.part_distances().at(part);
    }
    Json h;
    h["motion"] = hit.motion();
    h["segment"] = hit.segment();
    h["distance"] = hit.distance();
    h["label"] = hit.label();
    h["part_distances"] = std::move(parts);
    h["start"] = hit.start();
    h["end"] = hit.end();
    h["start_s"] = hit.start_s();
    h["end_s"] = hit.end_s();
    h["mirrored"] = hit.mirrored();
    hits.push_back(std::move(h));
  }
  Json out;
  out["hits"] = std::move(hits);
  return out;
}

namespace {

void PrintQueryTable(const v1::QueryRequest& req, const v1::QueryReply& reply) {
  if (reply.hits_size() == 0) {
    std::cout << "no hits\n";
    return;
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
  if (req.mirror()) std::cout << "mirrored";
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
    if (req.mirror()) std::cout << (hit.mirrored() ? "yes" : "no");
    std::cout << "\n";
  }
}

}  // namespace

int RunQuery(const Args& args) {
  CLI::App app;
  QueryFlags flags;
  AddQueryFlags(&app, &flags);
  int rc = ParseCommand(&app, args);
  if (rc >= 0) return rc;
  if (flags.batch_option->count() > 0) {
    for (const CLI::Option* o : {flags.motion_option, flags.segment_option, flags.file_option,
                                 flags.k_option, flags.weights_option, flags.offset_option,
                                 flags.mirror_option, flags.tempo_option}) {
      if (o->count() > 0) {
        return UsageError("query", "--batch takes every query's options from its line, not " +
                                       o->get_name());
      }
    }
    if (!flags.label.empty()) {
      return UsageError("query", "--batch takes every query's options from its line, not --label");
    }
    return RunQueryBatch(flags.batch, flags.client);
  }
  v1::QueryRequest req;
  std::string error;
  if (!BuildQueryRequest(flags, &req, &error)) {
    return UsageError("query", error);
  }
  std::unique_ptr<Client> client = Connect("query", flags.client, &rc);
  if (client == nullptr) return rc;
  grpc::ClientContext ctx;
  client->Prepare(&ctx);
  v1::QueryReply reply;
  grpc::Status status = client->stub()->Query(&ctx, req, &reply);
  if (!status.ok()) return ReportRpcError(status);
  if (flags.json) {
    PrintJson(QueryHitsJson(reply));
  } else {
    PrintQueryTable(req, reply);
  }
  return kExitOk;
}

}  // namespace cli
}  // namespace motiondb
