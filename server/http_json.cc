#include "server/http_json.h"

#include <cmath>

namespace motiondb {

using nlohmann::json;

int HttpStatusFor(const grpc::Status& status) {
  switch (status.error_code()) {
    case grpc::StatusCode::OK: return 200;
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::OUT_OF_RANGE: return 400;
    case grpc::StatusCode::UNAUTHENTICATED: return 401;
    case grpc::StatusCode::PERMISSION_DENIED: return 403;
    case grpc::StatusCode::NOT_FOUND: return 404;
    case grpc::StatusCode::ALREADY_EXISTS:
    case grpc::StatusCode::ABORTED: return 409;
    case grpc::StatusCode::FAILED_PRECONDITION: return 412;
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      // Busy (stream slots, threads) is not the request's size.
      return status.error_message().find("too many") == 0 ||
                     status.error_message().find("cannot start") == 0
                 ? 503
                 : 413;
    case grpc::StatusCode::UNIMPLEMENTED: return 501;
    case grpc::StatusCode::UNAVAILABLE: return 503;
    case grpc::StatusCode::DEADLINE_EXCEEDED: return 504;
    default: return 500;
  }
}

std::string ErrorJson(const grpc::Status& status) {
  json error = {{"code", GrpcCodeName(status.error_code())},
                {"message", status.error_message()}};
  return json{{"error", error}}.dump();
}

namespace {

json SegmentToJson(const v1::SegmentInfo& s) {
  return json{{"index", s.index()},
              {"start", s.start()},
              {"end", s.end()},
              {"start_s", s.start_s()},
              {"end_s", s.end_s()},
              {"frequencies_hz", s.frequencies_hz()},
              {"relative_error", s.relative_error()},
              {"rmse_mm", s.rmse_mm()},
              {"mpjpe_mm", s.mpjpe_mm()},
              {"oscillators", s.oscillators()},
              {"satellites", s.satellites()}};
}

// A JSON integer field that fits an int32, or INVALID_ARGUMENT naming it.
grpc::Status IntField(const json& value, const char* name, int* out) {
  if (!value.is_number_integer() || value.get<int64_t>() < INT32_MIN ||
      value.get<int64_t>() > INT32_MAX) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                        std::string(name) + ": must be an integer (got " + value.dump() + ")");
  }
  *out = static_cast<int>(value.get<int64_t>());
  return grpc::Status::OK;
}

grpc::Status Bad(const std::string& message) {
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, message);
}

grpc::Status WeightsFromJson(const json& weights, v1::QueryRequest* request) {
  if (!weights.is_object()) return Bad("weights: must be an object of part: weight");
  for (const auto& [part, weight] : weights.items()) {
    if (!weight.is_number()) {
      return Bad("weights: weight of '" + part + "' must be a number (got " + weight.dump() +
                 ")");
    }
    (*request->mutable_weights())[part] = weight.get<double>();
  }
  return grpc::Status::OK;
}

}  // namespace

json MotionInfoToJson(const v1::MotionInfo& info) {
  json out = {{"name", info.name()},
              {"label", info.label()},
              {"source_file", info.source_file()},
              {"fps", info.fps()},
              {"frames", info.frames()},
              {"duration_s", info.fps() > 0 ? info.frames() / info.fps() : 0.0},
              {"relative_error", info.relative_error()},
              {"mpjpe_mm", info.mpjpe_mm()},
              {"created_unix", info.created_unix()},
              {"segment_count", info.segment_count()},
              {"point_count", info.point_count()},
              {"segmentation", info.segmentation()},
              {"has_source", info.has_source()}};
  // Fields a reply does not carry are left out, never sent empty.
  if (!info.source_format().empty()) out["source_format"] = info.source_format();
  if (!info.content_hash().empty()) out["content_hash"] = info.content_hash();
  if (!info.basis().empty()) {
    out["basis"] = info.basis();
    out["oscillators"] = info.oscillators();
    out["satellites"] = info.satellites();
  }
  if (!info.centers().empty()) out["centers"] = info.centers();
  if (info.point_names_size() > 0) out["point_names"] = info.point_names();
  if (info.point_parents_size() > 0) out["point_parents"] = info.point_parents();
  if (!info.body_parts().empty()) {
    json parts = json::object();
    for (const auto& [part, list] : info.body_parts()) parts[part] = list.names();
    out["body_parts"] = std::move(parts);
  }
  if (info.segments_size() > 0) {
    json segments = json::array();
    for (const v1::SegmentInfo& s : info.segments()) segments.push_back(SegmentToJson(s));
    out["segments"] = std::move(segments);
  }
  return out;
}

json QueryReplyToJson(const v1::QueryReply& reply) {
  json hits = json::array();
  for (const v1::QueryHit& hit : reply.hits()) {
    json parts = json::object();
    for (const auto& [part, d] : hit.part_distances()) parts[part] = d;
    hits.push_back(json{{"motion", hit.motion()},
                        {"segment", hit.segment()},
                        {"distance", hit.distance()},
                        {"label", hit.label()},
                        {"part_distances", std::move(parts)},
                        {"start", hit.start()},
                        {"end", hit.end()},
                        {"start_s", hit.start_s()},
                        {"end_s", hit.end_s()},
                        {"mirrored", hit.mirrored()}});
  }
  return json{{"hits", std::move(hits)}};
}

json ListReplyToJson(const v1::ListMotionsReply& reply) {
  json motions = json::array();
  for (const v1::MotionInfo& m : reply.motions()) motions.push_back(MotionInfoToJson(m));
  return json{{"motions", std::move(motions)}, {"next_page_token", reply.next_page_token()}};
}

grpc::Status QueryRequestFromJson(const std::string& body, v1::QueryRequest* request) {
  const json query = json::parse(body, nullptr, /*allow_exceptions=*/false);
  if (query.is_discarded() || !query.is_object()) {
    return Bad("body: must be a JSON object like {\"motion\": NAME, \"weights\": {...}}");
  }
  for (const auto& [key, value] : query.items()) {
    int number = 0;
    grpc::Status st;
    if (key == "motion") {
      if (!value.is_string()) return Bad("motion: must be a string");
      request->set_motion(value.get<std::string>());
    } else if (key == "label") {
      if (!value.is_string()) return Bad("label: must be a string");
      request->set_label_filter(value.get<std::string>());
    } else if (key == "weights") {
      st = WeightsFromJson(value, request);
    } else if (key == "mirror" || key == "tempo_invariant") {
      if (!value.is_boolean()) return Bad(key + ": must be true or false");
      if (key == "mirror") {
        request->set_mirror(value.get<bool>());
      } else {
        request->set_tempo_invariant(value.get<bool>());
      }
    } else if (key == "segment" || key == "k" || key == "offset") {
      st = IntField(value, key.c_str(), &number);
      if (!st.ok()) return st;
      if (key == "segment") {
        request->set_segment(number);
        request->set_has_segment(true);
      } else if (key == "k") {
        request->set_k(number);
      } else {
        request->set_offset(number);
      }
    } else {
      return Bad("body: unknown field '" + key +
                 "' (motion, segment, k, weights, label, offset, mirror, tempo_invariant)");
    }
    if (!st.ok()) return st;
  }
  if (request->motion().empty()) return Bad("motion: a stored motion's name is required");
  return grpc::Status::OK;
}

json FramesToJson(const std::vector<std::string>& point_names, double fps, int first_frame,
                  int frames, const double* positions) {
  const size_t values = static_cast<size_t>(frames) * point_names.size() * 3;
  json flat = json::array();
  flat.get_ref<json::array_t&>().reserve(values);
  for (size_t i = 0; i < values; ++i) {
    const double v = positions[i];
    if (std::isfinite(v)) {
      flat.push_back(std::round(v * 100.0) / 100.0);
    } else {
      flat.push_back(nullptr);
    }
  }
  return json{{"point_names", point_names},
              {"fps", fps},
              {"first_frame", first_frame},
              {"frames", frames},
              {"positions", std::move(flat)}};
}

}  // namespace motiondb
