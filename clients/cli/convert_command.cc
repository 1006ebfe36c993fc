// motiondb convert: a motion file's positions (mm) as the CONTRACT position
// CSV, TRC or C3D.
#include <iostream>
#include <string>

#include "clients/cli/command_util.h"
#include "clients/cli/commands.h"
#include "clients/cli/position_output.h"
#include "core/base/motion.h"

namespace motiondb {
namespace cli {

namespace {

struct ConvertFlags {
  ReadFlags read;
  std::string out;
  CLI::Option* out_option = nullptr;
};

void AddConvertFlags(CLI::App* app, ConvertFlags* flags) {
  SetUpCommand(app, "convert",
               "convert FILE [--format ...] [--asf ...] --out "
               "FILE.csv|FILE.trc|FILE.c3d",
               "Writes a motion file's positions (mm) as the CONTRACT "
               "position CSV, TRC or C3D.");
  AddReadFlags(app, &flags->read);
  flags->out_option =
      app->add_option("--out", flags->out, "output file (.csv, .trc or .c3d)")
          ->type_name("FILE");
}

}  // namespace

int RunConvert(const Args& args) {
  CLI::App app;
  ConvertFlags flags;
  AddConvertFlags(&app, &flags);
  int rc = ParseWithOneFile(&app, flags.read, args);
  if (rc >= 0) return rc;
  if (flags.out_option->count() == 0) {
    return UsageError("convert", "--out is required");
  }
  Status st = CheckPositionsPath("--out", flags.out);
  if (!st.ok()) return ReportStatus("convert", st);
  Motion motion;
  rc = LoadMotion("convert", flags.read, &motion);
  if (rc >= 0) return rc;
  st = WritePositionsFile(flags.out, motion.point_names, motion.fps,
                          motion.positions);
  if (!st.ok()) {
    std::cerr << "motiondb convert: " << st.message() << "\n";
    return kExitRuntime;
  }
  std::cout << "wrote " << flags.out << ": " << motion.frames() << " frames, "
            << motion.points() << " points\n";
  return kExitOk;
}

}  // namespace cli
}  // namespace motiondb
