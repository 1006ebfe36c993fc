#include "clients/cli/position_output.h"


#include "core/base/text.h"
#include "core/io/motion_io.h"

namespace motiondb {
namespace cli {

Status CheckPositionsPath(const std::string& flag, const std::string& path) {
  const std::string ext = LowerExtension(path);
  if (ext == "csv" || ext == "trc" || ext == "c3d") return Status::OK();
  return Status::InvalidArgument(flag + ": '" + path +
                                 "' must end in .csv, .trc or .c3d");
}

Status WritePositionsFile(const std::string& path,
                          const std::vector<std::string>& point_names,
                          double fps, const Eigen::MatrixXd& positions) {
  MOTIONDB_RETURN_IF_ERROR(CheckPositionsPath("--out", path));
  if (LowerExtension(path) == "trc") {
    return ::motiondb::WritePositionsTrc(path, point_names, fps, positions);
  }
  if (LowerExtension(path) == "c3d") {
    return ::motiondb::WritePositionsC3d(path, point_names, fps, positions);
  }
  return WritePositionsCsv(path, point_names, fps, positions);
}

}  // namespace cli
}  // namespace motiondb
