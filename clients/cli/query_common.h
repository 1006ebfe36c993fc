// What `query` and `query --batch` share (internal to the CLI).
#ifndef MOTIONDB_CLIENTS_CLI_QUERY_COMMON_H_
#define MOTIONDB_CLIENTS_CLI_QUERY_COMMON_H_

#include <string>

#include "clients/cli/client.h"
#include "clients/cli/json_output.h"
#include "motiondb.grpc.pb.h"

namespace motiondb {
namespace cli {

// A motion file (and an .amc's skeleton: `asf`, else the subject's .asf
// beside it) as a clip upload; false with a message naming `flag` (the
// file) or "--asf" when a file cannot be read.
bool ReadClipUpload(const std::string& flag, const std::string& path,
                    const std::string& format, const std::string& asf,
                    v1::ClipUpload* clip, std::string* error);

// The CONTRACT `query --json` object: {"hits": [...]}.
Json QueryHitsJson(const v1::QueryReply& reply);

// `query --batch PATH`: one query object per line of PATH, one JSON line per
// query on stdout, in order. Exit 2 (nothing sent) when a line is not a
// valid query object, 1 when the call failed or any query got an error.
int RunQueryBatch(const std::string& path, const ClientFlags& flags);

}  // namespace cli
}  // namespace motiondb

#endif  // MOTIONDB_CLIENTS_CLI_QUERY_COMMON_H_
