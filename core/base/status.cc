#include "core/base/status.h"

namespace motiondb {

std::string Status::ToString() const {
  const char* name = "OK";
  switch (code_) {
    case Code::kOk: return "OK";
    case Code::kInvalidArgument: name = "InvalidArgument"; break;
    case Code::kNotFound: name = "NotFound"; break;
    case Code::kAlreadyExists: name = "AlreadyExists"; break;
    case Code::kCorruption: name = "Corruption"; break;
    case Code::kIOError: name = "IOError"; break;
    case Code::kResourceExhausted: name = "ResourceExhausted"; break;
    case Code::kUnimplemented: name = "Unimplemented"; break;
    case Code::kInternal: name = "Internal"; break;
    case Code::kFailedPrecondition: name = "FailedPrecondition"; break;
  }
  return std::string(name) + ": " + message_;
}

}  // namespace motiondb
