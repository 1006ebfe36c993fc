// JSON <-> proto for the browser viewer's HTTP API (server/http_gateway.h).
// Keys are the proto field names; the shapes are those of the CLI's --json
// output (CONTRACT.md) so a page and a script read the same objects.
#ifndef MOTIONDB_SERVER_HTTP_JSON_H_
#define MOTIONDB_SERVER_HTTP_JSON_H_

#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>
#include <nlohmann/json.hpp>

#include "motiondb.pb.h"
#include "proto/grpc_code_name.h"

namespace motiondb {

// The HTTP status that fits a gRPC error: 400 bad request, 401 token,
// 404 unknown motion, 413 oversize, 409/412 state, 503/504, 500 otherwise.
int HttpStatusFor(const grpc::Status& status);
// {"error": {"code": "NOT_FOUND", "message": ...}}
std::string ErrorJson(const grpc::Status& status);

nlohmann::json MotionInfoToJson(const v1::MotionInfo& info);
nlohmann::json QueryReplyToJson(const v1::QueryReply& reply);
nlohmann::json ListReplyToJson(const v1::ListMotionsReply& reply);

// A query line as `motiondb query --batch` reads it: {"motion": NAME,
// "segment": I, "k": N, "weights": {part: w}, "label": L, "offset": N};
// only "motion" is required. INVALID_ARGUMENT naming the field otherwise.
// Weights and ranges are checked by the service, not here.
grpc::Status QueryRequestFromJson(const std::string& body, v1::QueryRequest* request);

// Positions of `frames` frames of `points` points (3 doubles each, mm) as
// {"point_names", "fps", "first_frame", "frames", "positions": [flat]},
// rounded to 0.01 mm, null for a missing (NaN) coordinate.
nlohmann::json FramesToJson(const std::vector<std::string>& point_names, double fps,
                            int first_frame, int frames, const double* positions);

}  // namespace motiondb

#endif  // MOTIONDB_SERVER_HTTP_JSON_H_
