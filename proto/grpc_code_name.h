// The canonical name of a gRPC status code ("NOT_FOUND"), as the CLI and
// the HTTP gateway print it; part of motiondb_proto so both layers share it.
#ifndef MOTIONDB_PROTO_GRPC_CODE_NAME_H_
#define MOTIONDB_PROTO_GRPC_CODE_NAME_H_

#include <grpcpp/support/status.h>

namespace motiondb {

// "UNKNOWN" for a value that is not a code.
const char* GrpcCodeName(grpc::StatusCode code);

}  // namespace motiondb

#endif  // MOTIONDB_PROTO_GRPC_CODE_NAME_H_
