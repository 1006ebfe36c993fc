#include "core/io/trc_reader.h"

#include <Eigen/Core>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "core/io/reader_util.h"

namespace motiondb {
namespace trc {

namespace {

using reader_util::Quote;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Markers beyond this are surely not a TRC (protects memory on junk).
constexpr size_t kMaxMarkers = 100000;

std::vector<std::string> NonEmptyCells(std::string_view line, char delim) {
  std::vector<std::string> out;
  for (std::string& c : reader_util::SplitDelimited(line, delim, false)) {
    const std::string_view t = Trim(c);
    if (!t.empty()) out.emplace_back(t);
  }
  return out;
}

void AppendNumber(double v, std::string* out) {
  char buf[32];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), v);
  if (ec == std::errc()) out->append(buf, ptr);
}

Status Error(std::string_view source, int line, const std::string& message) {
  return Status::InvalidArgument(std::string(source) + ":" +
                                 std::to_string(line) + ": " + message);
}

// Reads the five header lines; checks the first says PathFileType.
Status ReadHeaderLines(reader_util::LineReader* lines, std::string_view source,
                       std::string_view header[5]) {
  for (int i = 0; i < 5; ++i) {
    if (!lines->Next(&header[i])) {
      return Error(source, std::max(1, lines->line()),
                   "unexpected end of file in the TRC header (expected 5 "
                   "header lines, got " +
                       std::to_string(i) + ")");
    }
  }
  if (!StartsWithIgnoreCase(Trim(header[0]), "PathFileType")) {
    const std::vector<std::string_view> first =
        reader_util::SplitWhitespace(header[0]);
    return Error(source, 1,
                 "not a TRC file: expected 'PathFileType', got " +
                     Quote(first.empty() ? std::string_view() : first[0]));
  }
  return Status::OK();
}

// Lines 2-3: keys and values (DataRate, NumFrames, Units, ...).
void ParseKeyValues(std::string_view key_line, std::string_view value_line,
                    char delim, TrcData* out) {
  const std::vector<std::string> keys = NonEmptyCells(key_line, delim);
  const std::vector<std::string> values = NonEmptyCells(value_line, delim);
  for (size_t i = 0; i < keys.size() && i < values.size(); ++i) {
    const std::string& k = keys[i];
    const std::string& v = values[i];
    double d = 0.0;
    const bool number = reader_util::ParseFiniteDouble(v, &d);
    if (EqualsIgnoreCase(k, "DataRate")) {
      if (number && d > 0.0) out->data_rate = d;
    } else if (EqualsIgnoreCase(k, "CameraRate")) {
      if (number && d > 0.0) out->camera_rate = d;
    } else if (EqualsIgnoreCase(k, "NumFrames")) {
      if (number && d >= 0.0 && d < 1e9)
        out->header_frames = static_cast<int>(d);
    } else if (EqualsIgnoreCase(k, "NumMarkers")) {
      if (number && d >= 0.0 && d < 1e9)
        out->header_markers = static_cast<int>(d);
    } else if (EqualsIgnoreCase(k, "Units")) {
      out->units = v;
    }
  }
}

// Line 4: names at columns 2, 5, 8, ...; line 5: X1 Y1 Z1 ... *markers is
// the larger of the two counts.
Status MarkerNames(std::string_view name_line, std::string_view xyz_line,
                   char delim, std::string_view source,
                   std::vector<std::string>* names, size_t* markers) {
  const std::vector<std::string> name_cells =
      reader_util::SplitDelimited(name_line, delim, false);
  if (name_cells.empty() ||
      !StartsWithIgnoreCase(Trim(name_cells[0]), "Frame")) {
    return Error(source, 4,
                 "expected 'Frame#' to start the marker-name line, got " +
                     Quote(name_cells.empty() ? std::string_view()
                                              : Trim(name_cells[0])));
  }
  for (size_t c = 2; c < name_cells.size(); c += 3) {
    names->emplace_back(Trim(name_cells[c]));
  }
  while (!names->empty() && names->back().empty()) names->pop_back();
  *markers = names->size();
  size_t xyz = 0;
  for (const std::string& c :
       reader_util::SplitDelimited(xyz_line, delim, false)) {
    if (!Trim(c).empty()) ++xyz;
  }
  *markers = std::max(*markers, (xyz + 2) / 3);
  return Status::OK();
}

// The data rows after the header: frame number, time, then coordinates
// (empty cells are missing). Widens *markers to the widest row.
Status ReadDataRows(reader_util::LineReader* lines, char delim,
                    std::string_view source, TrcData* out,
                    std::vector<std::vector<double>>* rows,
                    std::vector<double>* times, size_t* markers) {
  std::string_view raw;
  bool first_row = true;
  while (lines->Next(&raw)) {
    if (reader_util::IsBlankRow(raw, delim)) continue;
    const int line = lines->line();
    std::vector<std::string> cells =
        reader_util::SplitDelimited(raw, delim, false);
    while (!cells.empty() && Trim(cells.back()).empty()) cells.pop_back();
    if (cells.size() > 2 + 3 * kMaxMarkers) {
      return Error(source, line,
                   "more than " + std::to_string(kMaxMarkers) +
                       " markers in a row");
    }
    double frame_number = 0.0;
    if (!reader_util::ParseFiniteDouble(Trim(cells[0]), &frame_number)) {
      return Error(source, line,
                   "column 1: expected a frame number, got " +
                       Quote(Trim(cells[0])));
    }
    if (first_row) {
      out->first_frame_number =
          static_cast<int>(std::clamp(frame_number, -1e9, 1e9));
      first_row = false;
    }
    double t = kNaN;
    if (cells.size() > 1 && !Trim(cells[1]).empty() &&
        !reader_util::ParseDoubleOrNan(Trim(cells[1]), &t)) {
      return Error(source, line,
                   "column 2: bad time " + Quote(Trim(cells[1])));
    }
    std::vector<double> row;
    row.reserve(cells.size() > 2 ? cells.size() - 2 : 0);
    for (size_t c = 2; c < cells.size(); ++c) {
      const std::string_view cell = Trim(cells[c]);
      double v = kNaN;
      if (!cell.empty() && !reader_util::ParseDoubleOrNan(cell, &v)) {
        return Error(source, line,
                     "column " + std::to_string(c + 1) + ": bad number " +
                         Quote(cell));
      }
      row.push_back(v);
    }
    *markers = std::max(*markers, (row.size() + 2) / 3);
    rows->push_back(std::move(row));
    times->push_back(t);
  }
  return Status::OK();
}

// Unique, non-empty names for `markers` points.
void FinishNames(size_t markers, std::vector<std::string>* names) {
  names->resize(markers);
  std::map<std::string, int> seen;
  for (size_t i = 0; i < markers; ++i) {
    std::string& name = (*names)[i];
    if (name.empty()) name = "marker" + std::to_string(i + 1);
    const int n = ++seen[name];
    if (n > 1) name += "_" + std::to_string(n);
  }
}

// Rows (possibly ragged) to frames x (3 * markers); a point is all three
// coordinates or missing.
void FillPositions(const std::vector<std::vector<double>>& rows,
                   size_t markers, Eigen::MatrixXd* positions) {
  positions->resize(static_cast<Eigen::Index>(rows.size()),
                    static_cast<Eigen::Index>(3 * markers));
  for (size_t r = 0; r < rows.size(); ++r) {
    const std::vector<double>& row = rows[r];
    for (size_t m = 0; m < markers; ++m) {
      double v[3];
      bool ok = true;
      for (int k = 0; k < 3; ++k) {
        const size_t c = 3 * m + static_cast<size_t>(k);
        v[k] = c < row.size() ? row[c] : kNaN;
        ok = ok && std::isfinite(v[k]);
      }
      for (int k = 0; k < 3; ++k) {
        (*positions)(static_cast<Eigen::Index>(r),
                     static_cast<Eigen::Index>(3 * m + k)) = ok ? v[k] : kNaN;
      }
    }
  }
}

}  // namespace

Status ParseTrc(std::string_view text, std::string_view source_name,
                TrcData* trc) {
  text = reader_util::StripBom(text);
  reader_util::LineReader lines(text);
  std::string_view header[5];
  MOTIONDB_RETURN_IF_ERROR(ReadHeaderLines(&lines, source_name, header));
  const char delim =
      header[3].find('\t') != std::string_view::npos ? '\t' : ',';
  TrcData out;
  ParseKeyValues(header[1], header[2], delim, &out);
  std::vector<std::string> names;
  size_t markers = 0;
  MOTIONDB_RETURN_IF_ERROR(MarkerNames(header[3], header[4], delim,
                                       source_name, &names, &markers));
  std::vector<std::vector<double>> rows;
  std::vector<double> times;
  MOTIONDB_RETURN_IF_ERROR(ReadDataRows(&lines, delim, source_name, &out,
                                        &rows, &times, &markers));
  if (rows.empty()) {
    return Error(source_name, std::max(5, lines.line()),
                 "no data rows after the header");
  }
  if (markers == 0) {
    return Error(source_name, 4, "no markers (line 4 names none)");
  }
  // Rows may be ragged (short rows are missing samples), but a few wide
  // rows must not turn a small file into a huge matrix.
  const double cells =
      static_cast<double>(rows.size()) * 3.0 * static_cast<double>(markers);
  if (cells > 16.0 * static_cast<double>(text.size()) + (1 << 20)) {
    return Error(source_name, 5,
                 "table too sparse to hold in memory: " +
                     std::to_string(rows.size()) + " rows x " +
                     std::to_string(markers) + " markers from " +
                     std::to_string(text.size()) + " bytes");
  }
  FinishNames(markers, &names);
  FillPositions(rows, markers, &out.positions);
  out.names = std::move(names);
  out.times = std::move(times);
  *trc = std::move(out);
  return Status::OK();
}

Status ReadTrc(std::string_view text, std::string_view source_name,
               const ReadOptions& options, Motion* motion) {
  if (!std::isfinite(options.unit_scale_mm)) {
    return Status::InvalidArgument(std::string(source_name) +
                                   ": unit_scale_mm must be finite");
  }
  TrcData trc;
  MOTIONDB_RETURN_IF_ERROR(ParseTrc(text, source_name, &trc));
  double fps = trc.data_rate > 0.0 ? trc.data_rate : trc.camera_rate;
  if (!(fps > 0.0)) fps = reader_util::RateFromTimes(trc.times);
  if (options.fps > 0.0) fps = options.fps;
  if (!(fps > 0.0) || !std::isfinite(fps)) {
    return Status::InvalidArgument(
        std::string(source_name) +
        ": no frame rate (DataRate and CameraRate missing, Time column not "
        "increasing)");
  }
  return reader_util::FinishMarkerTable(
      source_name, "trc", options.unit_scale_mm, trc.units, fps,
      std::move(trc.names), std::move(trc.positions), motion);
}

std::string FormatTrc(const std::string& file_name,
                      const std::vector<std::string>& point_names, double fps,
                      const Eigen::MatrixXd& positions) {
  auto clean = [](std::string s) {
    for (char& c : s) {
      if (c == '\t' || c == '\n' || c == '\r') c = ' ';
    }
    return s;
  };
  const Eigen::Index frames = positions.rows();
  const size_t n = point_names.size();
  std::string out;
  out.reserve(static_cast<size_t>(frames) * (n * 3 * 12 + 16) + 256);
  out += "PathFileType\t4\t(X/Y/Z)\t" + clean(file_name) + "\n";
  out +=
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\t"
      "OrigDataStartFrame\tOrigNumFrames\n";
  std::string rate;
  AppendNumber(fps, &rate);
  out += rate + "\t" + rate + "\t" + std::to_string(frames) + "\t" +
         std::to_string(n) + "\tmm\t" + rate + "\t1\t" +
         std::to_string(frames) + "\n";
  out += "Frame#\tTime";
  for (const std::string& name : point_names)
    out += "\t" + clean(name) + "\t\t";
  out += "\n\t";
  for (size_t i = 1; i <= n; ++i) {
    const std::string k = std::to_string(i);
    out += "\tX" + k + "\tY" + k + "\tZ" + k;
  }
  out += "\n\n";
  for (Eigen::Index f = 0; f < frames; ++f) {
    out += std::to_string(f + 1);
    out.push_back('\t');
    AppendNumber(static_cast<double>(f) / fps, &out);
    for (Eigen::Index c = 0; c < positions.cols(); ++c) {
      out.push_back('\t');
      const double v = positions(f, c);
      if (std::isfinite(v)) AppendNumber(v, &out);
    }
    out.push_back('\n');
  }
  return out;
}

}  // namespace trc
}  // namespace motiondb
