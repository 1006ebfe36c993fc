// Small text helpers shared by the motion readers (ASF/AMC, C3D, TRC,
// CSV). Internal to core.
#ifndef MOTIONDB_CORE_IO_READER_UTIL_H_
#define MOTIONDB_CORE_IO_READER_UTIL_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/base/motion.h"
#include "core/base/text.h"
#include "core/base/status.h"

namespace motiondb {
namespace reader_util {


// Parses a whole token as a finite double ("+1", ".5", "1e3", "-0").
// Returns false on anything else, including "nan", "inf" and "".
bool ParseFiniteDouble(std::string_view token, double* value);

// Like ParseFiniteDouble, but also accepts "nan"/"NaN"/"-nan" (stored as
// NaN). Infinities are still rejected.
bool ParseDoubleOrNan(std::string_view token, double* value);

// Parses a whole token as a base-10 integer.
bool ParseInt64(std::string_view token, int64_t* value);

// Splits on runs of whitespace; no empty tokens.
std::vector<std::string_view> SplitWhitespace(std::string_view line);

// 'token' for messages: at most 40 bytes, non-printable bytes as \xNN.
std::string Quote(std::string_view s);

// Iterates the lines of a text ('\n', '\r\n' or a lone '\r' end a line);
// the line terminator is not part of the line. Lines are 1-based.
class LineReader {
 public:
  explicit LineReader(std::string_view text);

  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;

  // Returns false at the end of the text.
  bool Next(std::string_view* line);
  // Line number of the line last returned by Next (0 before the first).
  int line() const { return line_; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  int line_ = 0;
};

// Drops a leading UTF-8 byte order mark.
std::string_view StripBom(std::string_view text);

// Splits one line of a delimited table. With `quotes`, cells may be
// RFC 4180 quoted ("a,b" and "" for a quote). Cells are not trimmed.
std::vector<std::string> SplitDelimited(std::string_view line, char delimiter,
                                        bool quotes);

// True when every cell of the line is empty or whitespace.
bool IsBlankRow(std::string_view line, char delimiter);

// Millimetres per unit for a length-unit name ("mm", "millimeters", "cm",
// "m", "meters", "metres", truncations like "mete", "in", "inch"), or 0
// when the name is empty or unknown.
double LengthUnitToMm(std::string_view units);

// Unit rule for marker data without a stated unit: metres when the
// bounding box of every finite coordinate is under 20 units wide (a person
// or a room in metres), else millimetres. Returns 1000 or 1.
double InferMarkerUnitMm(const double* values, size_t count);

// Degrees to radians, for the angle channels of BVH and ASF/AMC.
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// Rounds rates within 0.01 of an integer ("59.9999" -> 60).
double SnapRate(double fps);

// Rate of a time column, (n - 1) / (t_last - t_first) over its finite
// times; 0 when fewer than two are finite or they do not increase.
double RateFromTimes(const std::vector<double>& times);

// Finishes a marker-table motion (TRC, CSV/TSV): scales `positions` to mm
// (`unit_scale_mm` if > 0, else the stated `units`, else inferred from the
// values), snaps `fps`, moves names and positions into `motion` with
// `format` and assigns body parts. InvalidArgument names `source_name` when
// a coordinate overflows in millimetres.
Status FinishMarkerTable(std::string_view source_name, const char* format,
                         double unit_scale_mm, std::string_view units,
                         double fps, std::vector<std::string> names,
                         Eigen::MatrixXd positions, Motion* motion);

}  // namespace reader_util
}  // namespace motiondb

#endif  // MOTIONDB_CORE_IO_READER_UTIL_H_
