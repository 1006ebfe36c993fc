#include "clients/cli/command_util.h"

#include <cstdio>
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

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

void AddReadFlags(CLI::App* app, ReadFlags* flags) {
  app->add_option("FILE", flags->files, "motion file (.bvh, ...)")
      ->type_name("");
  app->add_option("--format", flags->format,
                  "input format (default: from the file extension)")
      ->type_name("auto|bvh|amc|c3d|trc|csv");
  flags->asf_option =
      app->add_option("--asf", flags->asf,
                      "skeleton of an AMC file (default: the subject's .asf "
                      "beside it)")
          ->type_name("SKELETON.asf");
  flags->fps_option =
      app->add_option("--fps", flags->fps,
                      "override the frame rate the file states (AMC default "
                      "120)")
          ->type_name("F")
          ->transform(NumberRange(0.001, 100000.0));
  flags->body_parts_option =
      app->add_option("--body-parts", flags->body_parts,
                      "body-part map file overriding the built-in guess "
                      "(lines 'left_arm: LELB LWR*'; see "
                      "core/io/body_part_map.h)")
          ->type_name("MAP");
}

bool ReadOptionsFromFlags(const ReadFlags& flags, ReadOptions* options,
                          std::string* error) {
  static const char* const kFormats[] = {"auto", "bvh", "amc",
                                         "c3d",  "trc", "csv"};
  bool known = false;
  for (const char* f : kFormats) known = known || flags.format == f;
  if (!known) {
    *error = "--format: unknown format '" + flags.format +
             "' (expected auto, bvh, amc, c3d, trc or csv)";
    return false;
  }
  options->format = flags.format;
  if (flags.asf_option->count() > 0) {
    options->asf_path = flags.asf;
    if (options->asf_path.empty()) {
      *error = "--asf: a skeleton file is required";
      return false;
    }
  }
  if (flags.fps_option->count() > 0) options->fps = flags.fps;
  if (flags.body_parts_option->count() > 0) {
    options->body_part_map_path = flags.body_parts;
    if (options->body_part_map_path.empty()) {
      *error = "--body-parts: a map file is required";
      return false;
    }
  }
  return true;
}

int ParseWithOneFile(CLI::App* app, const ReadFlags& flags,
                     const std::vector<std::string>& args) {
  const int rc = ParseCommand(app, args);
  if (rc >= 0) return rc;
  if (flags.files.size() != 1) {
    return UsageError(app->get_name(),
                      flags.files.empty()
                          ? "missing FILE argument"
                          : "expected one FILE, got " +
                                std::to_string(flags.files.size()) + " ('" +
                                flags.files[1] + "')");
  }
  return -1;
}

int LoadMotion(const std::string& command, const ReadFlags& flags,
               Motion* motion) {
  ReadOptions options;
  std::string error;
  if (!ReadOptionsFromFlags(flags, &options, &error)) {
    return UsageError(command, error);
  }
  Status st = ReadMotionFile(flags.files[0], options, motion);
  if (!st.ok()) return ReportStatus(command, st);
  if (motion->point_parts.size() != motion->point_names.size()) {
    AssignBodyParts(motion);
  }
  return -1;
}

}  // namespace cli
}  // namespace motiondb
