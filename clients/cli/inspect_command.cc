// motiondb inspect: a motion file's frames, frame rate, points, body parts
// and missing data.
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include "clients/cli/command_util.h"
#include "clients/cli/commands.h"
#include "clients/cli/json_output.h"
#include "core/base/motion.h"

namespace motiondb {
namespace cli {

namespace {

struct InspectFlags {
  ReadFlags read;
  bool json = false;
};

void AddInspectFlags(CLI::App* app, InspectFlags* flags) {
  SetUpCommand(app, "inspect",
               "inspect FILE [--format auto|bvh|...] [--asf SKELETON.asf] "
               "[--json]",
               "Prints a motion file's frames, frame rate, joints/markers "
               "and their body parts.");
  AddReadFlags(app, &flags->read);
  app->add_flag("--json", flags->json, "print one JSON object")
      ->disable_flag_override();
}

struct InspectReport {
  std::vector<std::vector<std::string>> by_part;
  std::vector<std::string> unassigned;
  // Point samples (a point at a frame) with no position, and empty
  // coordinates (one per missing x, y or z).
  int missing_samples = 0;
  int missing_coordinates = 0;
};

void Inspect(const Motion& motion, InspectReport* report) {
  report->by_part.assign(kNumBodyParts, {});
  for (int p = 0; p < motion.points(); ++p) {
    const int part = motion.point_parts[p];
    if (part >= 0 && part < kNumBodyParts) {
      report->by_part[part].push_back(motion.point_names[p]);
    } else {
      report->unassigned.push_back(motion.point_names[p]);
    }
  }
  const Eigen::MatrixXd& x = motion.positions;
  for (Eigen::Index r = 0; r < x.rows(); ++r) {
    for (Eigen::Index c = 0; c + 2 < x.cols(); c += 3) {
      int empty = 0;
      for (int k = 0; k < 3; ++k) empty += std::isnan(x(r, c + k)) ? 1 : 0;
      report->missing_coordinates += empty;
      if (empty > 0) ++report->missing_samples;
    }
  }
}

bool IsTruncated(const Motion& motion) {
  for (const std::string& w : motion.warnings) {
    if (w.rfind("file is truncated", 0) == 0) return true;
  }
  return false;
}

void PrintInspectJson(const Motion& motion, const InspectReport& report) {
  Json body_parts = Json::object();
  for (int part = 0; part < kNumBodyParts; ++part) {
    body_parts[BodyPartName(part)] = report.by_part[part];
  }
  Json out;
  out["format"] = motion.source_format;
  out["frames"] = motion.frames();
  out["fps"] = motion.fps;
  out["units"] = "mm";
  out["markers"] = motion.point_names;
  out["body_parts"] = std::move(body_parts);
  out["motion"] = motion.name;
  out["duration_s"] = motion.duration_s();
  out["points"] = motion.points();
  out["unassigned"] = report.unassigned;
  out["missing_samples"] = report.missing_samples;
  out["missing_coordinates"] = report.missing_coordinates;
  out["truncated"] = IsTruncated(motion);
  out["warnings"] = motion.warnings;
  PrintJson(out);
}

void PrintInspectText(const Motion& motion, const InspectReport& report) {
  std::cout << motion.name << " (" << motion.source_format << "): "
            << motion.frames() << " frames at " << Fixed(motion.fps, 3)
            << " fps, " << Fixed(motion.duration_s(), 3) << " s, "
            << motion.points() << " points, units mm";
  if (report.missing_samples > 0) {
    std::cout << ", " << report.missing_samples << " missing samples";
  }
  std::cout << "\n";
  for (const std::string& w : motion.warnings) {
    std::cout << "  warning: " << w << "\n";
  }
  for (int part = 0; part < kNumBodyParts; ++part) {
    std::cout << "  " << BodyPartName(part) << " ("
              << report.by_part[part].size() << "):";
    for (const std::string& n : report.by_part[part]) std::cout << " " << n;
    std::cout << "\n";
  }
  if (!report.unassigned.empty()) {
    std::cout << "  unassigned (" << report.unassigned.size() << "):";
    for (const std::string& n : report.unassigned) std::cout << " " << n;
    std::cout << "\n";
  }
}

}  // namespace

int RunInspect(const Args& args) {
  CLI::App app;
  InspectFlags flags;
  AddInspectFlags(&app, &flags);
  int rc = ParseWithOneFile(&app, flags.read, args);
  if (rc >= 0) return rc;
  Motion motion;
  rc = LoadMotion("inspect", flags.read, &motion);
  if (rc >= 0) return rc;
  InspectReport report;
  Inspect(motion, &report);
  if (flags.json) {
    PrintInspectJson(motion, report);
  } else {
    PrintInspectText(motion, report);
  }
  return kExitOk;
}

}  // namespace cli
}  // namespace motiondb
