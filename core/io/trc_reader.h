// TRC (Motion Analysis / OpenSim marker trajectories): reading and writing.
// Internal to core; other layers go through core/io/motion_io.h.
//
// Layout read:
//   line 1  PathFileType  4  (X/Y/Z)  file name
//   line 2  DataRate CameraRate NumFrames NumMarkers Units OrigDataRate ...
//   line 3  the values of line 2's keys
//   line 4  Frame#  Time  NAME1 <empty> <empty> NAME2 ...
//   line 5  <empty> <empty> X1 Y1 Z1 X2 Y2 Z2 ...
//   then one row per frame: frame number, time, x y z per marker; rows with
//   only delimiters are skipped, an empty cell is a missing sample (NaN).
// Cells are tab separated, or comma separated when line 4 has no tab
// (pyomeca writes that variant). Empty cells of lines 2 and 3 are dropped
// before keys are matched to values (Rajagopal files use double tabs).
//
// The rows win over the header: the frame count is the number of data
// rows (NumFrames may disagree: pyomeca's markers.trc says 652 and holds 93
// rows) and the marker count is the largest of the names on line 4, the
// X/Y/Z labels on line 5 and the widest data row; NumMarkers is not
// trusted. Markers without a name are called "marker<k>" (1-based).
// fps: DataRate, else CameraRate, else from the Time column.
// Units: the Units value (mm, cm, m, ...); when missing or unknown, the
// marker unit rule of reader_util::InferMarkerUnitMm.
#ifndef MOTIONDB_CORE_IO_TRC_READER_H_
#define MOTIONDB_CORE_IO_TRC_READER_H_

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "core/base/status.h"

namespace motiondb {
namespace trc {

struct TrcData {
  double data_rate = 0.0;    // header DataRate (0 when missing)
  double camera_rate = 0.0;  // header CameraRate (0 when missing)
  int header_frames = -1;    // NumFrames, -1 when missing
  int header_markers = -1;   // NumMarkers, -1 when missing
  std::string units;         // as written
  std::vector<std::string> names;
  std::vector<double> times;  // one per row (NaN when the cell is empty)
  int first_frame_number = 0;
  // rows x (3 * names), file units; NaN = missing.
  Eigen::MatrixXd positions;
};

// Parses TRC text. Messages name the 1-based line (and column for cells):
// "walk.trc:9: column 14: bad number '12,5x'".
Status ParseTrc(std::string_view text, std::string_view source_name,
                TrcData* trc);

// Parse + units + fps + body parts. Fills source_format ("trc"), fps,
// point_names, point_parts and positions (mm).
Status ReadTrc(std::string_view text, std::string_view source_name,
               const ReadOptions& options, Motion* motion);

// TRC text for positions in millimetres (see WritePositionsTrc).
std::string FormatTrc(const std::string& file_name,
                      const std::vector<std::string>& point_names, double fps,
                      const Eigen::MatrixXd& positions);

}  // namespace trc
}  // namespace motiondb

#endif  // MOTIONDB_CORE_IO_TRC_READER_H_
