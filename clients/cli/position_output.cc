#include "clients/cli/position_output.h"

#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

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

Status WritePositionsFileAtomically(const std::string& path,
                                    const std::vector<std::string>& point_names,
                                    double fps, const Eigen::MatrixXd& positions,
                                    const Eigen::MatrixXf* residuals) {
  MOTIONDB_RETURN_IF_ERROR(CheckPositionsPath("--out", path));
  const std::string ext = LowerExtension(path);
  // Same folder (rename stays on one file system), same extension.
  std::string temp = path + ".tmp-XXXXXX." + ext;
  const int fd = mkstemps(temp.data(), static_cast<int>(ext.size()) + 1);
  if (fd < 0) {
    return Status::Internal(path + ": cannot create a file there: " +
                            std::strerror(errno));
  }
  // mkstemps makes the file 0600; give it the mode a new file gets.
  const mode_t mask = umask(0);
  umask(mask);
  const int chmod_rc = fchmod(fd, 0666 & ~mask);
  close(fd);
  Status st;
  if (chmod_rc != 0) {
    st = Status::Internal(temp + ": chmod failed: " + std::strerror(errno));
  } else if (ext == "trc") {
    st = WritePositionsTrc(temp, point_names, fps, positions);
  } else if (ext == "c3d") {
    st = WritePositionsC3d(temp, point_names, fps, positions, residuals);
  } else {
    st = WritePositionsCsv(temp, point_names, fps, positions);
  }
  if (st.ok() && std::rename(temp.c_str(), path.c_str()) != 0) {
    st = Status::Internal(path + ": cannot rename the written file onto it: " +
                          std::strerror(errno));
  }
  if (!st.ok()) std::remove(temp.c_str());
  return st;
}

}  // namespace cli
}  // namespace motiondb
