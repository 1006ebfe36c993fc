#include "clients/cli/command_util.h"

#include <cctype>
#include <filesystem>
#include <iostream>

namespace motiondb {
namespace cli {

int ExitCodeFor(const Status& status) {
  switch (status.code()) {
    case Status::Code::kOk:
      return kExitOk;
    case Status::Code::kInvalidArgument:
    case Status::Code::kNotFound:
    case Status::Code::kAlreadyExists:
    case Status::Code::kCorruption:
    case Status::Code::kIOError:
    case Status::Code::kUnimplemented:
      return kExitUsage;
    case Status::Code::kResourceExhausted:
    case Status::Code::kInternal:
    case Status::Code::kFailedPrecondition:
      return kExitRuntime;
  }
  return kExitRuntime;
}

int ReportStatus(const std::string& command, const Status& status) {
  std::cerr << "motiondb " << command << ": " << status.message() << "\n";
  return ExitCodeFor(status);
}

void AddReadFlags(FlagParser* flags) {
  flags->AddValue("--format", "auto|bvh|amc|c3d|trc|csv",
                  "input format (default: from the file extension)");
  flags->AddValue("--asf", "SKELETON.asf",
                  "skeleton of an AMC file (default: the subject's .asf "
                  "beside it)");
  flags->AddValue("--fps", "F",
                  "override the frame rate the file states (AMC default 120)");
  flags->AddValue("--body-parts", "MAP",
                  "body-part map file overriding the built-in guess "
                  "(lines 'left_arm: LELB LWR*'; see core/io/body_part_map.h)");
}

bool ReadOptionsFromFlags(const FlagParser& flags, ReadOptions* options,
                          std::string* error) {
  const std::string format = flags.Get("--format", "auto");
  static const char* const kFormats[] = {"auto", "bvh", "amc",
                                         "c3d",  "trc", "csv"};
  bool known = false;
  for (const char* f : kFormats) known = known || format == f;
  if (!known) {
    *error = "--format: unknown format '" + format +
             "' (expected auto, bvh, amc, c3d, trc or csv)";
    return false;
  }
  options->format = format;
  if (flags.Has("--asf")) {
    options->asf_path = flags.Get("--asf");
    if (options->asf_path.empty()) {
      *error = "--asf: a skeleton file is required";
      return false;
    }
  }
  if (flags.Has("--fps") &&
      !ParseDoubleFlag("--fps", flags.Get("--fps"), 0.001, 100000.0,
                       &options->fps, error)) {
    return false;
  }
  if (flags.Has("--body-parts")) {
    options->body_part_map_path = flags.Get("--body-parts");
    if (options->body_part_map_path.empty()) {
      *error = "--body-parts: a map file is required";
      return false;
    }
  }
  return true;
}

}  // namespace cli
}  // namespace motiondb
