// motiondb fill: a motion file with every missing sample of a point that
// has data somewhere filled (core/model/gap_fill.h), recorded samples
// written unchanged, as the position CSV, TRC or C3D.
#include <chrono>
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include "clients/cli/command_util.h"
#include "clients/cli/commands.h"
#include "clients/cli/json_output.h"
#include "clients/cli/position_output.h"
#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "core/model/gap_fill.h"

namespace motiondb {
namespace cli {

namespace {

// C3D residuals of the output: filled samples 0 (the C3D convention for a
// computed point), recorded ones as the input stored them, or 1 when the
// input had none.
constexpr float kFilledResidual = 0.0f;
constexpr float kRecordedWithoutResidual = 1.0f;

struct FillFlags {
  ReadFlags read;
  std::string out;
  std::string method = "combined";
  bool json = false;
  CLI::Option* out_option = nullptr;
};

void AddFillFlags(CLI::App* app, FillFlags* flags) {
  SetUpCommand(app, "fill",
               "fill FILE [--format ...] [--asf ...] --out "
               "FILE.csv|FILE.trc|FILE.c3d [--method M] [--json]",
               "Writes the recording with every missing sample of a point "
               "that has data somewhere filled; recorded samples are "
               "written unchanged.");
  AddReadFlags(app, &flags->read);
  flags->out_option =
      app->add_option("--out", flags->out, "output file (.csv, .trc or .c3d)")
          ->type_name("FILE");
  app->add_option("--method", flags->method,
                  "combined (default), or a baseline: linear, spline, svd")
      ->type_name("M");
  app->add_flag("--json", flags->json, "print one JSON object")
      ->disable_flag_override();
}

bool ParseMethod(const std::string& name, FillMethod* method) {
  for (FillMethod m : {FillMethod::kCombined, FillMethod::kLinear,
                       FillMethod::kCubicSpline, FillMethod::kIterativeSvd}) {
    if (name == FillMethodName(m)) {
      *method = m;
      return true;
    }
  }
  return false;
}

// The residuals to write: see kFilledResidual.
Eigen::MatrixXf OutputResiduals(const Eigen::MatrixXd& before,
                                const Eigen::MatrixXf& input_residuals) {
  const Eigen::Index frames = before.rows(), points = before.cols() / 3;
  const bool have = input_residuals.rows() == frames &&
                    input_residuals.cols() == points;
  Eigen::MatrixXf out(frames, points);
  for (Eigen::Index p = 0; p < points; ++p) {
    for (Eigen::Index f = 0; f < frames; ++f) {
      if (!before.block<1, 3>(f, 3 * p).allFinite()) {
        out(f, p) = kFilledResidual;
        continue;
      }
      const float r = have ? input_residuals(f, p) : kRecordedWithoutResidual;
      out(f, p) = r >= 0.0f && r < 32768.0f ? r : kRecordedWithoutResidual;
    }
  }
  return out;
}

void PrintFillReport(const FillFlags& flags, const Motion& motion,
                     const GapFillReport& report, double seconds) {
  const double longest_s = report.longest_gap_frames / motion.fps;
  if (flags.json) {
    Json out;
    out["filled_samples"] = report.filled_samples;
    out["gaps"] = report.gaps;
    out["longest_gap_s"] = longest_s;
    out["points_without_data"] = report.points_without_data;
    out["seconds"] = seconds;
    out["out"] = flags.out;
    out["frames"] = motion.frames();
    out["points"] = motion.points();
    out["method"] = flags.method;
    out["warnings"] = motion.warnings;
    PrintJson(out);
    return;
  }
  std::cout << "wrote " << flags.out << ": " << motion.frames()
            << " frames, " << motion.points() << " points; filled "
            << report.filled_samples << " samples in " << report.gaps
            << " gaps (longest " << Fixed(longest_s, 3) << " s)\n";
  if (!report.points_without_data.empty()) {
    std::cout << "points without data (left missing):";
    for (const std::string& n : report.points_without_data) {
      std::cout << " " << n;
    }
    std::cout << "\n";
  }
}

}  // namespace

int RunFill(const Args& args) {
  CLI::App app;
  FillFlags flags;
  AddFillFlags(&app, &flags);
  int rc = ParseWithOneFile(&app, flags.read, args);
  if (rc >= 0) return rc;
  if (flags.out_option->count() == 0) {
    return UsageError("fill", "--out is required");
  }
  GapFillOptions options;
  if (!ParseMethod(flags.method, &options.method)) {
    return UsageError("fill", "--method: unknown method '" + flags.method +
                                  "' (expected combined, linear, spline or "
                                  "svd)");
  }
  Status st = CheckPositionsPath("--out", flags.out);
  if (!st.ok()) return ReportStatus("fill", st);
  const auto start = std::chrono::steady_clock::now();
  ReadOptions read;
  std::string error;
  if (!ReadOptionsFromFlags(flags.read, &read, &error)) {
    return UsageError("fill", error);
  }
  Motion motion;
  Eigen::MatrixXf input_residuals;
  st = ReadMotionFileWithResiduals(flags.read.files[0], read, &motion,
                                   &input_residuals);
  if (!st.ok()) return ReportStatus("fill", st);
  for (const std::string& w : motion.warnings) {
    std::cerr << "motiondb fill: warning: " << flags.read.files[0] << ": " << w
              << "\n";
  }
  const Eigen::MatrixXd recorded = motion.positions;
  GapFillReport report;
  st = FillGaps(options, &motion, &report);
  if (!st.ok()) return ReportStatus("fill", st);
  const Eigen::MatrixXf residuals = OutputResiduals(recorded, input_residuals);
  st = WritePositionsFileAtomically(flags.out, motion.point_names, motion.fps,
                                    motion.positions, &residuals);
  if (!st.ok()) {
    std::cerr << "motiondb fill: " << st.message() << "\n";
    return kExitRuntime;
  }
  const double seconds = std::chrono::duration<double>(
                             std::chrono::steady_clock::now() - start)
                             .count();
  PrintFillReport(flags, motion, report, seconds);
  return kExitOk;
}

}  // namespace cli
}  // namespace motiondb
