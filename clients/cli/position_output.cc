#include "clients/cli/position_output.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/motion_io.h"

namespace motiondb {
namespace cli {

namespace {

std::string LowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

void AppendNumber(double v, std::string* out) {
  if (std::isnan(v)) return;  // missing sample: empty cell
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.4f", v);
  *out += buf;
}

}  // namespace

Status CheckPositionsPath(const std::string& flag, const std::string& path) {
  const std::string ext = LowerExtension(path);
  if (ext == ".csv" || ext == ".trc") return Status::OK();
  return Status::InvalidArgument(flag + ": '" + path +
                                 "' must end in .csv or .trc");
}

Status WritePositionsFile(const std::string& path,
                          const std::vector<std::string>& point_names,
                          double fps, const Eigen::MatrixXd& positions) {
  MOTIONDB_RETURN_IF_ERROR(CheckPositionsPath("--out", path));
  if (LowerExtension(path) == ".trc") {
    return WritePositionsTrc(path, point_names, fps, positions);
  }
  return WritePositionsCsv(path, point_names, fps, positions);
}

Status WritePositionsTrc(const std::string& path,
                         const std::vector<std::string>& point_names,
                         double fps, const Eigen::MatrixXd& positions) {
  const int points = static_cast<int>(point_names.size());
  if (positions.cols() != 3 * points) {
    return Status::InvalidArgument(
        path + ": positions have " + std::to_string(positions.cols()) +
        " columns for " + std::to_string(points) + " points");
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Status::IOError(path + ": cannot open for writing");
  const long frames = static_cast<long>(positions.rows());
  const std::string base = std::filesystem::path(path).filename().string();
  char rate[32];
  std::snprintf(rate, sizeof(rate), "%.6g", fps);
  std::string text;
  text += "PathFileType\t4\t(X/Y/Z)\t" + base + "\n";
  text +=
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\t"
      "OrigDataStartFrame\tOrigNumFrames\n";
  text += std::string(rate) + "\t" + rate + "\t" + std::to_string(frames) +
          "\t" + std::to_string(points) + "\tmm\t" + rate + "\t1\t" +
          std::to_string(frames) + "\n";
  text += "Frame#\tTime";
  for (const std::string& name : point_names) text += "\t" + name + "\t\t";
  text += "\n\t";
  for (int p = 0; p < points; ++p) {
    const std::string n = std::to_string(p + 1);
    text += "\tX" + n + "\tY" + n + "\tZ" + n;
  }
  text += "\n\n";
  out << text;
  for (long f = 0; f < frames; ++f) {
    std::string row = std::to_string(f + 1) + "\t";
    char t[32];
    std::snprintf(t, sizeof(t), "%.6f", fps > 0 ? f / fps : 0.0);
    row += t;
    for (int c = 0; c < 3 * points; ++c) {
      row += "\t";
      AppendNumber(positions(f, c), &row);
    }
    row += "\n";
    out << row;
  }
  out.flush();
  if (!out) return Status::IOError(path + ": write failed");
  return Status::OK();
}

}  // namespace cli
}  // namespace motiondb
