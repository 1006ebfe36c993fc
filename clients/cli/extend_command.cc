// motiondb extend: a motion file's frames reconstructed by its generator
// (core/model/generator.h), then --seconds of continuation.
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <limits>
#include <string>

#include "clients/cli/command_util.h"
#include "clients/cli/commands.h"
#include "clients/cli/json_output.h"
#include "clients/cli/position_output.h"
#include "core/base/motion.h"
#include "core/base/text.h"
#include "core/model/generator.h"

namespace motiondb {
namespace cli {

namespace {

struct ExtendFlags {
  ReadFlags read;
  double seconds = 0.0;
  std::string out;
  bool json = false;
  CLI::Option* seconds_option = nullptr;
  CLI::Option* out_option = nullptr;
};

void AddExtendFlags(CLI::App* app, ExtendFlags* flags) {
  SetUpCommand(app, "extend",
               "extend FILE [--format ...] [--asf ...] --seconds S --out "
               "FILE.csv|FILE.trc|FILE.c3d [--json]",
               "Fits the motion's cycle and drift and writes its frames "
               "(reconstructed)\nfollowed by S seconds of continuation, frame "
               "numbers and times continuing.");
  AddReadFlags(app, &flags->read);
  const double big = std::numeric_limits<double>::max();
  flags->seconds_option =
      app->add_option("--seconds", flags->seconds,
                      "seconds to add past the last frame (at most 600)")
          ->type_name("S")
          ->transform(NumberRange(-big, big));
  flags->out_option =
      app->add_option("--out", flags->out, "output file (.csv, .trc or .c3d)")
          ->type_name("FILE");
  app->add_flag("--json", flags->json, "print one JSON summary object")
      ->disable_flag_override();
}

// Writes to a temporary file beside `path`, then renames it over `path`, so
// a failure never leaves a partial output.
Status WriteAtomically(const std::string& path, const Motion& motion) {
  const std::string tmp = path + ".tmp" + std::to_string(getpid()) + "." +
                          LowerExtension(path);
  Status st = WritePositionsFile(tmp, motion.point_names, motion.fps,
                                 motion.positions);
  if (st.ok() && std::rename(tmp.c_str(), path.c_str()) != 0) {
    st = Status::IOError(path + ": cannot write");
  }
  if (!st.ok()) std::remove(tmp.c_str());
  return st;
}

void PrintExtendJson(const Motion& source, const Motion& extended,
                     const GeneratorModel& model, double seconds,
                     const std::string& out) {
  Json j;
  j["motion"] = source.name;
  j["frames"] = source.frames();
  j["extended_frames"] = extended.frames();
  j["fps"] = source.fps;
  j["seconds"] = seconds;
  j["points"] = source.points();
  j["kind"] = GeneratorKindName(model.kind);
  j["frequencies_hz"] = model.rhythm.frequencies_hz;
  j["rhythm_weight"] = model.rhythm_weight;
  j["fit_seconds"] = model.fit_seconds;
  j["out"] = out;
  PrintJson(j);
}

}  // namespace

int RunExtend(const Args& args) {
  CLI::App app;
  ExtendFlags flags;
  AddExtendFlags(&app, &flags);
  int rc = ParseWithOneFile(&app, flags.read, args);
  if (rc >= 0) return rc;
  if (flags.seconds_option->count() == 0) {
    return UsageError("extend", "--seconds is required");
  }
  if (flags.out_option->count() == 0) {
    return UsageError("extend", "--out is required");
  }
  // The frame limit needs the file's rate; the rest is checked up front.
  Status st = CheckGenerateSeconds("--seconds", flags.seconds, 1.0);
  if (st.ok()) st = CheckPositionsPath("--out", flags.out);
  if (!st.ok()) return ReportStatus("extend", st);
  Motion motion;
  rc = LoadMotion("extend", flags.read, &motion);
  if (rc >= 0) return rc;
  st = CheckGenerateSeconds("--seconds", flags.seconds, motion.fps);
  if (!st.ok()) return ReportStatus("extend", st);
  Motion extended;
  GeneratorModel model;
  st = ExtendMotion(motion, FitOptions(), flags.seconds, &extended, &model);
  if (!st.ok()) return ReportStatus("extend", st);
  st = WriteAtomically(flags.out, extended);
  if (!st.ok()) {
    std::cerr << "motiondb extend: " << st.message() << "\n";
    return kExitRuntime;
  }
  if (flags.json) {
    PrintExtendJson(motion, extended, model, flags.seconds, flags.out);
  } else {
    std::cout << "wrote " << flags.out << ": " << extended.frames()
              << " frames (" << motion.frames() << " + "
              << extended.frames() - motion.frames() << "), "
              << motion.points() << " points\n";
  }
  return kExitOk;
}

}  // namespace cli
}  // namespace motiondb
