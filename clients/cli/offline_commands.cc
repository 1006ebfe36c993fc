// inspect, fit, convert: commands that read motion files locally.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "clients/cli/command_util.h"
#include "clients/cli/commands.h"
#include "clients/cli/flags.h"
#include "clients/cli/json.h"
#include "clients/cli/position_output.h"
#include "core/model/fit.h"
#include "core/model/model_selection.h"
#include "core/base/motion.h"
#include "core/io/motion_io.h"

namespace motiondb {
namespace cli {

namespace {

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

// Parses flags and the single FILE argument; returns -1 to continue, or an
// exit code (help printed, usage error reported).
int ParseWithOneFile(FlagParser* flags, const Args& args) {
  const int rc = ParseFlags(flags, args);
  if (rc >= 0) return rc;
  if (flags->positional().size() != 1) {
    return UsageError(flags->command(),
                      flags->positional().empty()
                          ? "missing FILE argument"
                          : "expected one FILE, got " +
                                std::to_string(flags->positional().size()) +
                                " (argument " +
                                std::to_string(
                                    flags->positional_positions()[1]) +
                                ")");
  }
  return -1;
}

// Loads the FILE named on the command line; returns -1 on success.
int LoadMotion(const FlagParser& flags, Motion* motion) {
  ReadOptions options;
  std::string error;
  if (!ReadOptionsFromFlags(flags, &options, &error)) {
    return UsageError(flags.command(), error);
  }
  Status st = ReadMotionFile(flags.positional()[0], options, motion);
  if (!st.ok()) return ReportStatus(flags.command(), st);
  if (motion->point_parts.size() != motion->point_names.size()) {
    AssignBodyParts(motion);
  }
  return -1;
}

}  // namespace

int RunInspect(const Args& args) {
  FlagParser flags("inspect",
                   "inspect FILE [--format auto|bvh|...] [--asf SKELETON.asf] "
                   "[--json]",
                   "Prints a motion file's frames, frame rate, joints/markers "
                   "and their body parts.");
  flags.AllowPositional("FILE", "motion file (.bvh, ...)");
  AddReadFlags(&flags);
  flags.AddBool("--json", "print one JSON object");
  int rc = ParseWithOneFile(&flags, args);
  if (rc >= 0) return rc;
  Motion motion;
  rc = LoadMotion(flags, &motion);
  if (rc >= 0) return rc;

  std::vector<std::vector<std::string>> by_part(kNumBodyParts);
  std::vector<std::string> unassigned;
  for (int p = 0; p < motion.points(); ++p) {
    const int part = motion.point_parts[p];
    if (part >= 0 && part < kNumBodyParts) {
      by_part[part].push_back(motion.point_names[p]);
    } else {
      unassigned.push_back(motion.point_names[p]);
    }
  }
  int missing = 0;
  for (Eigen::Index r = 0; r < motion.positions.rows(); ++r) {
    for (Eigen::Index c = 0; c < motion.positions.cols(); ++c) {
      if (std::isnan(motion.positions(r, c))) ++missing;
    }
  }

  if (flags.Has("--json")) {
    JsonWriter w;
    w.BeginObject();
    w.KeyString("format", motion.source_format);
    w.KeyInt("frames", motion.frames());
    w.KeyDouble("fps", motion.fps);
    w.KeyString("units", "mm");
    w.Key("markers").BeginArray();
    for (const std::string& n : motion.point_names) w.String(n);
    w.EndArray();
    w.Key("body_parts").BeginObject();
    for (int part = 0; part < kNumBodyParts; ++part) {
      w.Key(BodyPartName(part)).BeginArray();
      for (const std::string& n : by_part[part]) w.String(n);
      w.EndArray();
    }
    w.EndObject();
    w.KeyString("motion", motion.name);
    w.KeyDouble("duration_s", motion.duration_s());
    w.KeyInt("points", motion.points());
    w.Key("unassigned").BeginArray();
    for (const std::string& n : unassigned) w.String(n);
    w.EndArray();
    w.KeyInt("missing_samples", missing);
    w.EndObject();
    std::cout << w.str() << "\n";
    return kExitOk;
  }
  std::cout << motion.name << " (" << motion.source_format << "): "
            << motion.frames() << " frames at " << Fixed(motion.fps, 3)
            << " fps, " << Fixed(motion.duration_s(), 3) << " s, "
            << motion.points() << " points, units mm";
  if (missing > 0) std::cout << ", " << missing << " missing samples";
  std::cout << "\n";
  for (int part = 0; part < kNumBodyParts; ++part) {
    std::cout << "  " << BodyPartName(part) << " (" << by_part[part].size()
              << "):";
    for (const std::string& n : by_part[part]) std::cout << " " << n;
    std::cout << "\n";
  }
  if (!unassigned.empty()) {
    std::cout << "  unassigned (" << unassigned.size() << "):";
    for (const std::string& n : unassigned) std::cout << " " << n;
    std::cout << "\n";
  }
  return kExitOk;
}

int RunFit(const Args& args) {
  FlagParser flags(
      "fit",
      "fit FILE [--format ...] [--asf ...] [--oscillators N] [--satellites M]\n"
      "           [--basis paper|torus|harmonic|polynomial]\n"
      "           [--segments none|auto|F1,F2,...] "
      "[--frequency-markers NAME,...]\n"
      "           [--out RECONSTRUCTION.csv|.trc|.c3d] [--json]",
      "Fits a centralized network (oscillators + satellites) to a motion "
      "file and\nreports the fit error; --out writes the reconstruction.");
  flags.AllowPositional("FILE", "motion file (.bvh, ...)");
  AddReadFlags(&flags);
  flags.AddValue("--oscillators", "N", "oscillator centers (default 2)");
  flags.AddValue("--satellites", "M", "satellites per segment (default 100)");
  flags.AddValue("--basis", "KIND",
                 "paper|torus|harmonic|polynomial (default torus)");
  flags.AddValue("--segments", "none|auto|F1,...",
                 "interior cut frames, or auto (AICc-optimal cuts); default "
                 "none: one segment");
  flags.AddValue("--frequency-markers", "NAME,...",
                 "points driving the frequency search (default automatic)");
  flags.AddValue("--search", "spectral|grid",
                 "frequency candidates: spectral peaks (default) or the "
                 "paper's uniform grid (random vectors for > 2 oscillators)");
  flags.AddValue("--grid-points", "N",
                 "--search grid: points per oscillator (default: spaced "
                 "1/(8 duration), at most 400)");
  flags.AddValue("--min-hz", "HZ", "lowest frequency searched");
  flags.AddValue("--max-hz", "HZ", "highest frequency searched (default 4)");
  flags.AddValue("--out", "FILE", "write the reconstruction (.csv, .trc or .c3d)");
  flags.AddBool("--json", "print one JSON object (CONTRACT keys)");
  int rc = ParseWithOneFile(&flags, args);
  if (rc >= 0) return rc;

  FitOptions options;
  std::string error;
  long long n = 0;
  if (flags.Has("--oscillators")) {
    if (!ParseIntFlag("--oscillators", flags.Get("--oscillators"), 1, 16, &n,
                      &error)) {
      return UsageError("fit", error);
    }
    options.oscillators = static_cast<int>(n);
  }
  if (flags.Has("--satellites")) {
    if (!ParseIntFlag("--satellites", flags.Get("--satellites"), 1, 1000000,
                      &n, &error)) {
      return UsageError("fit", error);
    }
    options.satellites = static_cast<int>(n);
  }
  if (flags.Has("--basis") &&
      !ParseBasisKind(flags.Get("--basis"), &options.basis)) {
    return UsageError("fit", "--basis: unknown basis '" + flags.Get("--basis") +
                                 "' (expected paper, torus, harmonic or "
                                 "polynomial)");
  }
  const std::string segments = flags.Get("--segments", "none");
  const bool auto_segments = segments == "auto";
  if (segments != "none" && !auto_segments &&
      !ParseIntListFlag("--segments", segments, &options.cuts, &error)) {
    return UsageError("fit", error);
  }
  if (flags.Has("--frequency-markers") &&
      !ParseNameListFlag("--frequency-markers",
                         flags.Get("--frequency-markers"),
                         &options.frequency_markers, &error)) {
    return UsageError("fit", error);
  }
  const std::string search = flags.Get("--search", "spectral");
  if (search == "grid") {
    options.search = FrequencySearchKind::kUniformGrid;
  } else if (search != "spectral") {
    return UsageError("fit", "--search: unknown search '" + search +
                                 "' (expected spectral or grid)");
  }
  if (flags.Has("--grid-points")) {
    if (!ParseIntFlag("--grid-points", flags.Get("--grid-points"), 2, 1000, &n,
                      &error)) {
      return UsageError("fit", error);
    }
    options.grid_points = static_cast<int>(n);
  }
  double hz = 0;
  if (flags.Has("--min-hz")) {
    if (!ParseDoubleFlag("--min-hz", flags.Get("--min-hz"), 0, 1000, &hz,
                         &error)) {
      return UsageError("fit", error);
    }
    options.min_hz = hz;
  }
  if (flags.Has("--max-hz")) {
    if (!ParseDoubleFlag("--max-hz", flags.Get("--max-hz"), 0, 1000, &hz,
                         &error)) {
      return UsageError("fit", error);
    }
    options.max_hz = hz;
  }
  const std::string out_path = flags.Get("--out");
  if (flags.Has("--out")) {
    Status st = CheckPositionsPath("--out", out_path);
    if (!st.ok()) return ReportStatus("fit", st);
  }

  Motion motion;
  rc = LoadMotion(flags, &motion);
  if (rc >= 0) return rc;
  Status st = ValidateFitOptions(options, motion);
  if (!st.ok()) return ReportStatus("fit", st);
  // --segments auto: cut where the content changes, split segments the
  // network misses; without --oscillators/--satellites each segment's size
  // is the AICc choice (core/model/segmentation.h, core/model/model_selection.h).
  if (auto_segments) {
    options.auto_segments = true;
    options.auto_size = !flags.Has("--oscillators") && !flags.Has("--satellites");
  }
  MotionModel model;
  st = FitMotion(motion, options, &model);
  if (!st.ok()) {
    std::cerr << "motiondb fit: " << st.message() << "\n";
    return st.code() == Status::Code::kInvalidArgument ? kExitUsage
                                                       : kExitRuntime;
  }
  // --frequency-markers: also fit with frequencies searched on the other
  // points and on all points, so the transfer's cost shows both ways.
  std::vector<TransferWay> transfer;
  if (!options.frequency_markers.empty()) {
    st = CompareFrequencyTransfer(motion, options, options.frequency_markers,
                                  &transfer);
    if (!st.ok()) return ReportStatus("fit", st);
  }
  if (!out_path.empty()) {
    Eigen::MatrixXd recon;
    st = ReconstructMotion(model, &recon);
    if (st.ok()) {
      st = WritePositionsFile(out_path, motion.point_names, motion.fps, recon);
    }
    if (!st.ok()) {
      std::cerr << "motiondb fit: " << st.message() << "\n";
      return kExitRuntime;
    }
  }

  const int satellites = model.segments.empty()
                             ? options.satellites
                             : model.segments[0].basis.satellites();
  const int oscillators = model.segments.empty()
                              ? options.oscillators
                              : model.segments[0].basis.oscillators;
  const char* basis = model.segments.empty()
                          ? BasisKindName(options.basis)
                          : BasisKindName(model.segments[0].basis.kind);
  if (flags.Has("--json")) {
    JsonWriter w;
    w.BeginObject();
    w.KeyString("motion", motion.name);
    w.KeyInt("frames", motion.frames());
    w.KeyDouble("fps", motion.fps);
    w.KeyDouble("duration_s", motion.duration_s());
    w.KeyDouble("fit_seconds", model.fit_seconds);
    w.KeyString("basis", basis);
    w.KeyInt("oscillators", oscillators);
    w.KeyInt("satellites", satellites);
    w.Key("segments").BeginArray();
    for (const SegmentModel& seg : model.segments) {
      w.BeginObject();
      w.KeyInt("start", seg.start);
      w.KeyInt("end", seg.end);
      w.KeyInt("oscillators", seg.basis.oscillators);
      w.KeyInt("satellites", seg.basis.satellites());
      w.Key("frequencies_hz").BeginArray();
      for (double f : seg.frequencies_hz) w.Double(f);
      w.EndArray();
      w.KeyDouble("relative_error", seg.relative_error);
      w.KeyDouble("rmse_mm", seg.rmse_mm);
      w.KeyDouble("mpjpe_mm", seg.mpjpe_mm);
      w.EndObject();
    }
    w.EndArray();
    w.KeyDouble("relative_error", model.relative_error);
    w.KeyDouble("mpjpe_mm", model.mpjpe_mm);
    w.KeyInt("points", motion.points());
    w.KeyString("format", motion.source_format);
    w.KeyString("search", options.search == FrequencySearchKind::kUniformGrid
                              ? "grid"
                              : "spectral");
    if (!transfer.empty()) {
      w.Key("frequency_transfer").BeginArray();
      for (const TransferWay& way : transfer) {
        w.BeginObject();
        w.KeyString("search_on", way.search_on);
        w.KeyInt("search_points", static_cast<int>(way.search_points.size()));
        w.Key("frequencies_hz").BeginArray();
        for (const SegmentModel& seg : way.model.segments) {
          w.BeginArray();
          for (double f : seg.frequencies_hz) w.Double(f);
          w.EndArray();
        }
        w.EndArray();
        w.KeyDouble("mpjpe_mm", way.model.mpjpe_mm);
        w.KeyDouble("relative_error", way.model.relative_error);
        w.KeyDouble("mpjpe_markers_mm", way.mpjpe_markers_mm);
        w.KeyDouble("mpjpe_others_mm", way.mpjpe_others_mm);
        w.KeyDouble("relative_error_markers", way.relative_error_markers);
        w.KeyDouble("relative_error_others", way.relative_error_others);
        w.EndObject();
      }
      w.EndArray();
    }
    if (!out_path.empty()) w.KeyString("out", out_path);
    w.EndObject();
    std::cout << w.str() << "\n";
    return kExitOk;
  }
  std::cout << motion.name << ": " << motion.frames() << " frames at "
            << Fixed(motion.fps, 3) << " fps (" << Fixed(motion.duration_s(), 2)
            << " s), " << motion.points() << " points\n";
  std::cout << "fit: " << basis << " basis, " << oscillators
            << " oscillators, " << satellites << " satellites, "
            << Fixed(model.fit_seconds, 3) << " s\n";
  for (size_t i = 0; i < model.segments.size(); ++i) {
    const SegmentModel& seg = model.segments[i];
    std::cout << "  segment " << i << " [" << seg.start << ", " << seg.end
              << "): frequencies";
    for (double f : seg.frequencies_hz) std::cout << " " << Fixed(f, 4);
    std::cout << " Hz, relative_error " << Fixed(seg.relative_error, 5)
              << ", rmse " << Fixed(seg.rmse_mm, 2) << " mm, mpjpe "
              << Fixed(seg.mpjpe_mm, 2) << " mm\n";
  }
  std::cout << "overall: relative_error " << Fixed(model.relative_error, 5)
            << ", mpjpe " << Fixed(model.mpjpe_mm, 2) << " mm\n";
  if (!transfer.empty()) {
    std::cout << "frequency transfer (mpjpe mm: all / named markers / "
                 "others):\n";
    for (const TransferWay& way : transfer) {
      std::cout << "  searched on " << way.search_on << " ("
                << way.search_points.size() << " points): "
                << Fixed(way.model.mpjpe_mm, 2) << " / "
                << Fixed(way.mpjpe_markers_mm, 2) << " / "
                << Fixed(way.mpjpe_others_mm, 2) << "\n";
    }
  }
  if (!out_path.empty()) std::cout << "wrote " << out_path << "\n";
  return kExitOk;
}

int RunConvert(const Args& args) {
  FlagParser flags("convert",
                   "convert FILE [--format ...] [--asf ...] --out "
                   "FILE.csv|FILE.trc|FILE.c3d",
                   "Writes a motion file's positions (mm) as the CONTRACT "
                   "position CSV, TRC or C3D.");
  flags.AllowPositional("FILE", "motion file (.bvh, ...)");
  AddReadFlags(&flags);
  flags.AddValue("--out", "FILE", "output file (.csv, .trc or .c3d)");
  int rc = ParseWithOneFile(&flags, args);
  if (rc >= 0) return rc;
  if (!flags.Has("--out")) return UsageError("convert", "--out is required");
  const std::string out_path = flags.Get("--out");
  Status st = CheckPositionsPath("--out", out_path);
  if (!st.ok()) return ReportStatus("convert", st);
  Motion motion;
  rc = LoadMotion(flags, &motion);
  if (rc >= 0) return rc;
  st = WritePositionsFile(out_path, motion.point_names, motion.fps,
                          motion.positions);
  if (!st.ok()) {
    std::cerr << "motiondb convert: " << st.message() << "\n";
    return kExitRuntime;
  }
  std::cout << "wrote " << out_path << ": " << motion.frames() << " frames, "
            << motion.points() << " points\n";
  return kExitOk;
}

}  // namespace cli
}  // namespace motiondb
