// CSV/TSV marker tables. Internal to core; other layers go through
// core/io/motion_io.h.
//
// Two layouts are read:
//  * A table with one header row (after optional '#' comment lines):
//    per marker three columns NAME_x NAME_y NAME_z (also NAME_X, "NAME X",
//    NAME.x, NAME-x, NAME:x) or NAME[0] NAME[1] NAME[2] (kineticstoolkit;
//    a NAME[3] homogeneous column is ignored); optional frame columns
//    (frame, frame#, sample, ...) are ignored, an optional time column
//    (time, time_s, "time (s)", t, ...) gives the rate. Other columns are
//    ignored. This is also the CONTRACT position CSV that
//    WritePositionsCsv writes (frame,time_s,NAME_x,NAME_y,NAME_z,...).
//  * A Vicon Nexus export: a "Trajectories" line, the rate, marker names
//    (one per X/Y/Z triple), "Frame,Sub Frame,X,Y,Z,...", a units row, then
//    data up to the next blank line.
// Delimiter: tab when the header row has one, else comma (RFC 4180 quotes
// allowed), else semicolon. Empty cells and "nan" are missing samples; a
// point is all three coordinates or missing (NaN).
// fps: ReadOptions::fps when > 0; else the Vicon rate; else from the time
// column; else a "<number> Hz" in a leading comment line; else an error.
// Units: ReadOptions::unit_scale_mm when > 0; else the Vicon units row;
// else reader_util::InferMarkerUnitMm (metres when the capture is < 20
// units wide, else millimetres).
#ifndef MOTIONDB_CORE_IO_CSV_READER_H_
#define MOTIONDB_CORE_IO_CSV_READER_H_

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "core/base/status.h"

namespace motiondb {
namespace csv {

struct CsvData {
  bool vicon = false;  // the Vicon Nexus layout
  char delimiter = ',';
  std::vector<std::string> names;
  std::vector<double> times;  // per row; empty without a time column
  double stated_rate = 0.0;   // Vicon rate line; 0 when absent
  double comment_rate = 0.0;  // "<n> Hz" in a comment; 0 when absent
  std::string units;          // Vicon units row; empty when absent
  // rows x (3 * names), file units; NaN = missing.
  Eigen::MatrixXd positions;
};

// Parses the text. Messages name the 1-based line, and the column for
// cells: "walk.csv:7: column 5: bad number 'abc'".
Status ParseCsv(std::string_view text, std::string_view source_name,
                CsvData* csv);

// Parse + units + fps + body parts. Fills source_format ("csv"), fps,
// point_names, point_parts and positions (mm).
Status ReadCsv(std::string_view text, std::string_view source_name,
               const ReadOptions& options, Motion* motion);

}  // namespace csv
}  // namespace motiondb

#endif  // MOTIONDB_CORE_IO_CSV_READER_H_
