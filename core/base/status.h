// Status: the result of every fallible call in MotionDB (LevelDB style).
// No exceptions cross a layer boundary; callers branch on ok() and pass the
// message to the user unchanged. Codes map one to one onto gRPC codes.
#ifndef MOTIONDB_CORE_BASE_STATUS_H_
#define MOTIONDB_CORE_BASE_STATUS_H_

#include <string>
#include <utility>

namespace motiondb {

class Status {
 public:
  enum class Code {
    kOk = 0,
    kInvalidArgument,
    kNotFound,
    kAlreadyExists,
    kCorruption,
    kIOError,
    kResourceExhausted,
    kUnimplemented,
    kInternal,
    kFailedPrecondition,  // the call cannot run on this state (e.g. nothing kept to redo it from)
  };

  Status() = default;
  static Status OK() { return Status(); }
  static Status InvalidArgument(std::string m) { return Status(Code::kInvalidArgument, std::move(m)); }
  static Status NotFound(std::string m) { return Status(Code::kNotFound, std::move(m)); }
  static Status AlreadyExists(std::string m) { return Status(Code::kAlreadyExists, std::move(m)); }
  static Status Corruption(std::string m) { return Status(Code::kCorruption, std::move(m)); }
  static Status IOError(std::string m) { return Status(Code::kIOError, std::move(m)); }
  static Status ResourceExhausted(std::string m) { return Status(Code::kResourceExhausted, std::move(m)); }
  static Status Unimplemented(std::string m) { return Status(Code::kUnimplemented, std::move(m)); }
  static Status Internal(std::string m) { return Status(Code::kInternal, std::move(m)); }
  static Status FailedPrecondition(std::string m) {
    return Status(Code::kFailedPrecondition, std::move(m));
  }

  bool ok() const { return code_ == Code::kOk; }
  Code code() const { return code_; }
  const std::string& message() const { return message_; }
  // "InvalidArgument: <message>", or "OK".
  std::string ToString() const;

 private:
  Status(Code c, std::string m) : code_(c), message_(std::move(m)) {}
  Code code_ = Code::kOk;
  std::string message_;
};

// Returns from the enclosing function when `expr` yields a non-OK Status.
#define MOTIONDB_RETURN_IF_ERROR(expr)        \
  do {                                        \
    ::motiondb::Status _st = (expr);          \
    if (!_st.ok()) return _st;                \
  } while (0)

}  // namespace motiondb

#endif  // MOTIONDB_CORE_BASE_STATUS_H_
