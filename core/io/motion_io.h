// Reading motions from files or uploaded bytes, and writing positions.
#ifndef MOTIONDB_CORE_IO_MOTION_IO_H_
#define MOTIONDB_CORE_IO_MOTION_IO_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/base/motion.h"
#include "core/base/status.h"

namespace motiondb {

struct ReadOptions {
  // "auto" (by extension: .bvh, .amc/.asf, .c3d, .trc, .csv/.tsv), "bvh",
  // "amc", "c3d", "trc", "csv" (CSV and TSV marker tables).
  std::string format = "auto";
  // Millimetres per file length unit; <= 0 infers it (BVH: CMU cgspeed
  // files use 1/0.45 inch, files whose skeleton is metre-sized use metres).
  double unit_scale_mm = 0.0;
  // ASF/AMC: the skeleton an .amc needs. ReadMotionFile reads `asf_path`
  // when set; otherwise it uses the subject's .asf in the AMC's folder (the
  // .asf whose name is the longest prefix of the AMC's name followed by
  // '_': CMU 10_01.amc -> 10.asf, HDM_dg_06-03_03_120.amc -> HDM_dg.asf),
  // else the only .asf there. ParseMotion never opens files: it needs the
  // ASF bytes in `asf_text` (asf_path then only names it in messages).
  // Non-empty `asf_text` wins over `asf_path` in both.
  std::string asf_path;
  std::string asf_text;
  // Frames per second; > 0 replaces the rate the file states (or, for AMC,
  // which states none, the CMU default of 120).
  double fps = 0.0;
  // Body-part override (format in core/io/body_part_map.h) applied after the
  // built-in guess. ReadMotionFile reads `body_part_map_path` when set and
  // `body_part_map_text` is empty; ParseMotion only uses the text (the path
  // then only names it in messages).
  std::string body_part_map_path;
  std::string body_part_map_text;
};

// Reads `path`; motion->name is the file name without extension.
// Errors name the file and the line or byte offset.
Status ReadMotionFile(const std::string& path, const ReadOptions& options,
                      Motion* motion);

// ReadMotionFile that also sets *residuals for a C3D file: frames x
// points, the residual of every recorded sample as stored, NaN for missing
// samples (and for every sample of a file whose residuals are unusable).
// Other formats leave *residuals empty.
Status ReadMotionFileWithResiduals(const std::string& path,
                                   const ReadOptions& options, Motion* motion,
                                   Eigen::MatrixXf* residuals);

// Parses the bytes of a file in `format` ("bvh", ...; "auto" guesses from
// `source_name`'s extension). `source_name` is used in messages and as the
// motion name (without extension); no file is opened.
Status ParseMotion(const std::string& bytes, const std::string& source_name,
                   const ReadOptions& options, Motion* motion);

// Writes the CONTRACT position CSV: frame,time_s,NAME_x,NAME_y,NAME_z,...
// `positions` is frames x (3 * names); NaN cells are written empty.
Status WritePositionsCsv(const std::string& path,
                         const std::vector<std::string>& point_names,
                         double fps, const Eigen::MatrixXd& positions);

// Writes a TRC file (tab separated, Units mm, DataRate = fps, frames
// numbered from 1, Time = frame / fps) that ReadMotionFile reads back.
// `positions` is frames x (3 * names); NaN cells are written empty.
Status WritePositionsTrc(const std::string& path,
                         const std::vector<std::string>& point_names,
                         double fps, const Eigen::MatrixXd& positions);

// Writes a C3D file (Intel byte order, float points, POINT:UNITS mm,
// POINT:RATE = fps, no analog data) that ReadMotionFile reads back within
// float precision. Labels longer than 255 characters are cut. NaN samples
// are written as invalid (negative residual) and read back as NaN; the
// others get residual 0, or, when `residuals` is given (frames x points),
// their value from it (each must be in [0, 32768), a valid residual).
Status WritePositionsC3d(const std::string& path,
                         const std::vector<std::string>& point_names,
                         double fps, const Eigen::MatrixXd& positions,
                         const Eigen::MatrixXf* residuals = nullptr);

// Reads a whole file into *bytes; IOError names the path.
Status ReadFileBytes(const std::string& path, std::string* bytes);

// The skeleton ReadMotionFile uses for `amc_path` when no asf_path is given
// (see ReadOptions::asf_path): sets *asf_path, or InvalidArgument naming the
// folder when none or several candidates fit.
Status FindAsfForAmc(const std::string& amc_path, std::string* asf_path);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_IO_MOTION_IO_H_
