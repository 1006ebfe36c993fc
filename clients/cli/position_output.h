// Writing reconstructed/converted positions to the file types the CONTRACT
// allows for --out: the position CSV or TRC (both written by core).
#ifndef MOTIONDB_CLIENTS_CLI_POSITION_OUTPUT_H_
#define MOTIONDB_CLIENTS_CLI_POSITION_OUTPUT_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/base/status.h"

namespace motiondb {
namespace cli {

// InvalidArgument naming `flag` unless `path` ends in .csv or .trc
// (case-insensitive). Call before doing expensive work.
Status CheckPositionsPath(const std::string& flag, const std::string& path);

// Writes frames x (3 * names) millimetre positions to `path`, choosing the
// format from the extension. NaN samples are written as empty cells.
Status WritePositionsFile(const std::string& path,
                          const std::vector<std::string>& point_names,
                          double fps, const Eigen::MatrixXd& positions);

// WritePositionsFile through a temporary file beside `path` that is
// renamed over it once complete: a failed write leaves no partial `path`
// (and any earlier file there untouched). `residuals` (C3D only, frames x
// points) as for WritePositionsC3d.
Status WritePositionsFileAtomically(const std::string& path,
                                    const std::vector<std::string>& point_names,
                                    double fps, const Eigen::MatrixXd& positions,
                                    const Eigen::MatrixXf* residuals);

}  // namespace cli
}  // namespace motiondb

#endif  // MOTIONDB_CLIENTS_CLI_POSITION_OUTPUT_H_
