// motiondb fit: fits a centralized network to a motion file and reports the
// fit error (CONTRACT.md `fit --json`).
#include <iostream>
#include <string>
#include <vector>

#include "clients/cli/command_util.h"
#include "clients/cli/commands.h"
#include "clients/cli/fit_flags.h"
#include "clients/cli/json_output.h"
#include "clients/cli/position_output.h"
#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "core/model/fit.h"

namespace motiondb {
namespace cli {

namespace {

struct FitCommandFlags {
  ReadFlags read;
  FitFlags fit;  // shared with ingest and resegment, defaults included
  std::string frequency_markers;
  std::string search = "spectral";
  int grid_points = 0;
  double min_hz = 0.0;
  double max_hz = 0.0;
  std::string out;
  bool json = false;
  CLI::Option* markers_option = nullptr;
  CLI::Option* grid_points_option = nullptr;
  CLI::Option* min_hz_option = nullptr;
  CLI::Option* max_hz_option = nullptr;
};

void AddFitCommandFlags(CLI::App* app, FitCommandFlags* f) {
  SetUpCommand(
      app, "fit",
      "fit FILE [--format ...] [--asf ...] [--oscillators N] [--satellites M]\n"
      "           [--basis paper|torus|harmonic|polynomial] "
      "[--centers harmonic|nonlinear]\n"
      "           [--segments none|auto|F1,F2,...] "
      "[--frequency-markers NAME,...]\n"
      "           [--out RECONSTRUCTION.csv|.trc|.c3d] [--json]",
      "Fits a centralized network (oscillators + satellites) to a motion "
      "file and\nreports the fit error; --out writes the reconstruction. "
      "The fit flags and their\ndefaults are ingest's (--segments auto: cut "
      "where the motion changes, each\nsegment sized by AICc), so --out "
      "previews what ingest stores.");
  AddReadFlags(app, &f->read);
  AddFitFlags(app, &f->fit);
  f->markers_option =
      app->add_option("--frequency-markers", f->frequency_markers,
                      "points driving the frequency search (default "
                      "automatic)")
          ->type_name("NAME,...");
  app->add_option("--search", f->search,
                  "frequency candidates: spectral peaks (default) or the "
                  "paper's uniform grid (random vectors for > 2 oscillators)")
      ->type_name("spectral|grid");
  f->grid_points_option =
      app->add_option("--grid-points", f->grid_points,
                      "--search grid: points per oscillator (default: "
                      "spaced 1/(8 duration), at most 400)")
          ->type_name("N")
          ->transform(IntRange(2, 1000));
  f->min_hz_option = app->add_option("--min-hz", f->min_hz,
                                     "lowest frequency searched")
                         ->type_name("HZ")
                         ->transform(NumberRange(0, 1000));
  f->max_hz_option = app->add_option("--max-hz", f->max_hz,
                                     "highest frequency searched (default 4)")
                         ->type_name("HZ")
                         ->transform(NumberRange(0, 1000));
  app->add_option("--out", f->out,
                  "write the reconstruction (.csv, .trc or .c3d)")
      ->type_name("FILE");
  app->add_flag("--json", f->json, "print one JSON object (CONTRACT keys)")
      ->disable_flag_override();
}

// FitOptions from the parsed flags: the shared fit flags as ingest reads
// them, then fit's own. False with a message naming the flag.
bool FitCommandOptions(const FitCommandFlags& f, FitOptions* options,
                       std::string* error) {
  if (!FitOptionsFromFlags(f.fit, options, error)) return false;
  if (f.markers_option->count() > 0 &&
      !ParseNameList("--frequency-markers", f.frequency_markers,
                     &options->frequency_markers, error)) {
    return false;
  }
  if (f.search == "grid") {
    options->search = FrequencySearchKind::kUniformGrid;
  } else if (f.search != "spectral") {
    *error = "--search: unknown search '" + f.search +
             "' (expected spectral or grid)";
    return false;
  }
  if (f.grid_points_option->count() > 0) options->grid_points = f.grid_points;
  if (f.min_hz_option->count() > 0) options->min_hz = f.min_hz;
  if (f.max_hz_option->count() > 0) options->max_hz = f.max_hz;
  return true;
}

// What fit prints: the model, the size it ended up with, and the transfer
// comparison of --frequency-markers.
struct FitResult {
  MotionModel model;
  std::vector<TransferWay> transfer;
  int oscillators = 0;
  int satellites = 0;
  const char* basis = "";
  const char* centers = "";
};

// Fits, compares the frequency transfer and writes --out; returns -1 on
// success, else the exit code after reporting the error.
int FitAndWrite(const Motion& motion, const FitOptions& options,
                const std::string& out_path, FitResult* result) {
  Status st = ValidateFitOptions(options, motion);
  if (!st.ok()) return ReportStatus("fit", st);
  st = FitMotion(motion, options, &result->model);
  if (!st.ok()) {
    std::cerr << "motiondb fit: " << st.message() << "\n";
    return st.code() == Status::Code::kInvalidArgument ? kExitUsage
                                                       : kExitRuntime;
  }
  // --frequency-markers: also fit with frequencies searched on the other
  // points and on all points, so the transfer's cost shows both ways.
  if (!options.frequency_markers.empty()) {
    st = CompareFrequencyTransfer(motion, options, options.frequency_markers,
                                  &result->transfer);
    if (!st.ok()) return ReportStatus("fit", st);
  }
  if (!out_path.empty()) {
    Eigen::MatrixXd recon;
    st = ReconstructMotion(result->model, &recon);
    if (st.ok()) {
      st = WritePositionsFile(out_path, motion.point_names, motion.fps, recon);
    }
    if (!st.ok()) {
      std::cerr << "motiondb fit: " << st.message() << "\n";
      return kExitRuntime;
    }
  }
  const std::vector<SegmentModel>& segments = result->model.segments;
  result->satellites = segments.empty() ? options.satellites
                                        : segments[0].basis.satellites();
  result->oscillators = segments.empty() ? options.oscillators
                                         : segments[0].basis.oscillators;
  result->basis = segments.empty() ? BasisKindName(options.basis)
                                   : BasisKindName(segments[0].basis.kind);
  result->centers = segments.empty() ? CenterKindName(options.centers)
                                     : CenterKindName(segments[0].basis.centers);
  return -1;
}

Json TransferJson(const std::vector<TransferWay>& transfer) {
  Json ways = Json::array();
  for (const TransferWay& way : transfer) {
    Json frequencies = Json::array();
    for (const SegmentModel& seg : way.model.segments) {
      frequencies.push_back(seg.frequencies_hz);
    }
    Json w;
    w["search_on"] = way.search_on;
    w["search_points"] = static_cast<int>(way.search_points.size());
    w["frequencies_hz"] = std::move(frequencies);
    w["mpjpe_mm"] = way.model.mpjpe_mm;
    w["relative_error"] = way.model.relative_error;
    w["mpjpe_markers_mm"] = way.mpjpe_markers_mm;
    w["mpjpe_others_mm"] = way.mpjpe_others_mm;
    w["relative_error_markers"] = way.relative_error_markers;
    w["relative_error_others"] = way.relative_error_others;
    ways.push_back(std::move(w));
  }
  return ways;
}

void PrintFitJson(const Motion& motion, const FitOptions& options,
                  const FitResult& r, const std::string& out_path) {
  Json segments = Json::array();
  for (const SegmentModel& seg : r.model.segments) {
    Json s;
    s["start"] = seg.start;
    s["end"] = seg.end;
    s["oscillators"] = seg.basis.oscillators;
    s["satellites"] = seg.basis.satellites();
    s["frequencies_hz"] = seg.frequencies_hz;
    s["relative_error"] = seg.relative_error;
    s["rmse_mm"] = seg.rmse_mm;
    s["mpjpe_mm"] = seg.mpjpe_mm;
    segments.push_back(std::move(s));
  }
  Json out;
  out["motion"] = motion.name;
  out["frames"] = motion.frames();
  out["fps"] = motion.fps;
  out["duration_s"] = motion.duration_s();
  out["fit_seconds"] = r.model.fit_seconds;
  out["basis"] = r.basis;
  out["centers"] = r.centers;
  out["oscillators"] = r.oscillators;
  out["satellites"] = r.satellites;
  out["segments"] = std::move(segments);
  out["relative_error"] = r.model.relative_error;
  out["mpjpe_mm"] = r.model.mpjpe_mm;
  out["points"] = motion.points();
  out["format"] = motion.source_format;
  out["search"] = options.search == FrequencySearchKind::kUniformGrid
                      ? "grid"
                      : "spectral";
  if (!r.transfer.empty()) out["frequency_transfer"] = TransferJson(r.transfer);
  if (!out_path.empty()) out["out"] = out_path;
  PrintJson(out);
}

void PrintFitText(const Motion& motion, const FitResult& r,
                  const std::string& out_path) {
  std::cout << motion.name << ": " << motion.frames() << " frames at "
            << Fixed(motion.fps, 3) << " fps (" << Fixed(motion.duration_s(), 2)
            << " s), " << motion.points() << " points\n";
  std::cout << "fit: " << r.basis << " basis, " << r.oscillators
            << " oscillators, " << r.satellites << " satellites, "
            << Fixed(r.model.fit_seconds, 3) << " s\n";
  if (std::string(r.centers) != "harmonic") std::cout << "centers: " << r.centers << "\n";
  for (size_t i = 0; i < r.model.segments.size(); ++i) {
    const SegmentModel& seg = r.model.segments[i];
    std::cout << "  segment " << i << " [" << seg.start << ", " << seg.end
              << "): frequencies";
    for (double f : seg.frequencies_hz) std::cout << " " << Fixed(f, 4);
    std::cout << " Hz, relative_error " << Fixed(seg.relative_error, 5)
              << ", rmse " << Fixed(seg.rmse_mm, 2) << " mm, mpjpe "
              << Fixed(seg.mpjpe_mm, 2) << " mm\n";
  }
  std::cout << "overall: relative_error " << Fixed(r.model.relative_error, 5)
            << ", mpjpe " << Fixed(r.model.mpjpe_mm, 2) << " mm\n";
  if (!r.transfer.empty()) {
    std::cout << "frequency transfer (mpjpe mm: all / named markers / "
                 "others):\n";
    for (const TransferWay& way : r.transfer) {
      std::cout << "  searched on " << way.search_on << " ("
                << way.search_points.size() << " points): "
                << Fixed(way.model.mpjpe_mm, 2) << " / "
                << Fixed(way.mpjpe_markers_mm, 2) << " / "
                << Fixed(way.mpjpe_others_mm, 2) << "\n";
    }
  }
  if (!out_path.empty()) std::cout << "wrote " << out_path << "\n";
}

}  // namespace

int RunFit(const Args& args) {
  CLI::App app;
  FitCommandFlags flags;
  AddFitCommandFlags(&app, &flags);
  int rc = ParseWithOneFile(&app, flags.read, args);
  if (rc >= 0) return rc;
  FitOptions options;
  std::string error;
  if (!FitCommandOptions(flags, &options, &error)) {
    return UsageError("fit", error);
  }
  if (app.count("--out") > 0) {
    Status st = CheckPositionsPath("--out", flags.out);
    if (!st.ok()) return ReportStatus("fit", st);
  }
  Motion motion;
  rc = LoadMotion("fit", flags.read, &motion);
  if (rc >= 0) return rc;
  FitResult result;
  rc = FitAndWrite(motion, options, flags.out, &result);
  if (rc >= 0) return rc;
  if (flags.json) {
    PrintFitJson(motion, options, result, flags.out);
  } else {
    PrintFitText(motion, result, flags.out);
  }
  return kExitOk;
}

}  // namespace cli
}  // namespace motiondb
