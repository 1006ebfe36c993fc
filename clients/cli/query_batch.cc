// motiondb query --batch: many queries in QueryBatch calls of up to 1024.
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "clients/cli/client.h"
#include "clients/cli/command_line.h"
#include "clients/cli/json_output.h"
#include "clients/cli/query_common.h"
#include "core/base/text.h"

namespace motiondb {
namespace cli {

namespace {

constexpr int kQueriesPerCall = 1024;  // the server's kMaxBatchQueries

bool IsInteger(const Json& v) { return v.is_number_integer() || v.is_number_unsigned(); }

// The integer field `key` of a line; false with a message when it is not one.
bool IntField(const Json& line, const char* key, int64_t lo, int64_t hi,
              int64_t* out, std::string* error) {
  const Json& v = line[key];
  if (!IsInteger(v) || v.get<int64_t>() < lo || v.get<int64_t>() > hi) {
    *error = std::string(key) + ": expected an integer in " + std::to_string(lo) +
             ".." + std::to_string(hi);
    return false;
  }
  *out = v.get<int64_t>();
  return true;
}

bool StringField(const Json& line, const char* key, std::string* out, std::string* error) {
  if (!line[key].is_string()) {
    *error = std::string(key) + ": expected a string";
    return false;
  }
  *out = line[key].get<std::string>();
  return true;
}

bool BoolField(const Json& line, const char* key, bool* out, std::string* error) {
  if (!line[key].is_boolean()) {
    *error = std::string(key) + ": expected true or false";
    return false;
  }
  *out = line[key].get<bool>();
  return true;
}

// The target of one line: "motion" (with an optional "segment") or "file"
// (with optional "format" and "asf").
bool TargetFromJson(const Json& line, v1::QueryRequest* req, std::string* error) {
  const bool by_motion = line.contains("motion"), by_file = line.contains("file");
  if (by_motion == by_file) {
    *error = by_motion ? "\"motion\" and \"file\" are exclusive"
                       : "one of \"motion\" or \"file\" is required";
    return false;
  }
  if (line.contains("segment") && !by_motion) {
    *error = "\"segment\" needs \"motion\"";
    return false;
  }
  if (by_motion) {
    if (!StringField(line, "motion", req->mutable_motion(), error)) return false;
    req->set_segment(-1);
    if (!line.contains("segment")) return true;
    int64_t segment = 0;
    if (!IntField(line, "segment", 0, 1000000000, &segment, error)) return false;
    req->set_segment(static_cast<int>(segment));
    req->set_has_segment(true);
    return true;
  }
  std::string path, format = "auto", asf;
  if (!StringField(line, "file", &path, error)) return false;
  if (line.contains("format") && !StringField(line, "format", &format, error)) return false;
  if (line.contains("asf") && !StringField(line, "asf", &asf, error)) return false;
  return ReadClipUpload("file", path, format, asf, req->mutable_clip(), error);
}

// One line of the batch file as a query; false with a message.
bool QueryFromJson(const Json& line, v1::QueryRequest* req, std::string* error) {
  if (!line.is_object()) {
    *error = "not a JSON object";
    return false;
  }
  static const char* kKeys[] = {"motion", "segment", "file", "format", "asf",
                                "k", "weights", "label", "offset", "mirror",
                                "tempo_invariant"};
  for (const auto& item : line.items()) {
    bool known = false;
    for (const char* key : kKeys) known = known || item.key() == key;
    if (!known) {
      *error = "unknown key \"" + item.key() + "\"";
      return false;
    }
  }
  if (!TargetFromJson(line, req, error)) return false;
  int64_t value = 0;
  if (line.contains("k")) {
    if (!IntField(line, "k", 1, 10000, &value, error)) return false;
    req->set_k(static_cast<int>(value));
  }
  if (line.contains("offset")) {
    if (!IntField(line, "offset", 0, 1000000000, &value, error)) return false;
    req->set_offset(static_cast<int>(value));
  }
  if (line.contains("label") && !StringField(line, "label", req->mutable_label_filter(), error)) {
    return false;
  }
  bool flag = false;
  if (line.contains("mirror")) {
    if (!BoolField(line, "mirror", &flag, error)) return false;
    req->set_mirror(flag);
  }
  if (line.contains("tempo_invariant")) {
    if (!BoolField(line, "tempo_invariant", &flag, error)) return false;
    req->set_tempo_invariant(flag);
  }
  if (!line.contains("weights")) return true;
  const Json& weights = line["weights"];
  if (!weights.is_object()) {
    *error = "weights: expected an object of part: weight";
    return false;
  }
  for (const auto& item : weights.items()) {
    if (!item.value().is_number()) {
      *error = "weights." + item.key() + ": expected a number";
      return false;
    }
    (*req->mutable_weights())[item.key()] = item.value().get<double>();
  }
  return true;
}

// Every query of the file; false after reporting the first bad line.
bool ReadBatchFile(const std::string& path, std::vector<v1::QueryRequest>* queries) {
  std::ifstream in(path);
  if (!in) {
    UsageError("query", "--batch: cannot open " + path);
    return false;
  }
  std::string text;
  for (int line_no = 1; std::getline(in, text); ++line_no) {
    if (Trim(text).empty()) continue;
    const Json line = Json::parse(text, nullptr, /*allow_exceptions=*/false);
    std::string error;
    v1::QueryRequest req;
    if (line.is_discarded()) error = "not valid JSON";
    if (error.empty() && !QueryFromJson(line, &req, &error)) {
      if (error.empty()) error = "bad query";
    }
    if (!error.empty()) {
      UsageError("query", path + ":" + std::to_string(line_no) + ": " + error);
      return false;
    }
    queries->push_back(std::move(req));
  }
  return true;
}

Json ErrorJson(int code, const std::string& message) {
  Json error;
  error["code"] = GrpcCodeName(static_cast<grpc::StatusCode>(code));
  error["message"] = message;
  Json out;
  out["error"] = std::move(error);
  return out;
}

}  // namespace

int RunQueryBatch(const std::string& path, const ClientFlags& flags) {
  std::vector<v1::QueryRequest> queries;
  if (!ReadBatchFile(path, &queries)) return kExitUsage;
  int rc = 0;
  std::unique_ptr<Client> client = Connect("query", flags, &rc);
  if (client == nullptr) return rc;
  bool any_failed = false;
  for (size_t first = 0; first < queries.size(); first += kQueriesPerCall) {
    v1::QueryBatchRequest req;
    const size_t last = std::min(queries.size(), first + kQueriesPerCall);
    for (size_t i = first; i < last; ++i) *req.add_queries() = std::move(queries[i]);
    grpc::ClientContext ctx;
    client->Prepare(&ctx);
    v1::QueryBatchReply reply;
    grpc::Status status = client->stub()->QueryBatch(&ctx, req, &reply);
    if (!status.ok()) return ReportRpcError(status);
    for (int i = 0; i < reply.results_size(); ++i) {
      const v1::QueryBatchResult& result = reply.results(i);
      if (result.code() != 0) {
        any_failed = true;
        // The server numbers entries within its call; name the file's.
        std::string message = result.message();
        const std::string prefix = "queries[" + std::to_string(i) + "]: ";
        if (message.compare(0, prefix.size(), prefix) == 0) message.erase(0, prefix.size());
        PrintJson(ErrorJson(result.code(), message));
        continue;
      }
      v1::QueryReply one;
      *one.mutable_hits() = result.hits();
      PrintJson(QueryHitsJson(one));
    }
  }
  return any_failed ? kExitRuntime : kExitOk;
}

}  // namespace cli
}  // namespace motiondb
