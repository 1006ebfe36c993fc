#include "core/io/csv_reader.h"

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/io/reader_util.h"

namespace motiondb {
namespace csv {

namespace {

using reader_util::Quote;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool IsTimeColumn(std::string_view c) {
  static constexpr const char* kNames[] = {
      "time", "time_s",  "time (s)",  "time(s)",  "time[s]", "time [s]",
      "t",    "seconds", "timestamp", "time_sec", "times"};
  for (const char* n : kNames) {
    if (EqualsIgnoreCase(c, n)) return true;
  }
  return false;
}

bool IsFrameColumn(std::string_view c) {
  static constexpr const char* kNames[] = {
      "frame",       "frame#",       "frames",   "frame_number",
      "framenumber", "frame number", "sample",   "samples",
      "index",       "sub frame",    "subframe", "#"};
  for (const char* n : kNames) {
    if (EqualsIgnoreCase(c, n)) return true;
  }
  return false;
}

// "LFHD_x" -> ("LFHD", 0); "C7[2]" -> ("C7", 2); "C7[3]" -> ("C7", 3).
// Returns false when the header names no coordinate.
bool SplitCoordinate(std::string_view c, std::string* name, int* axis) {
  if (c.size() >= 4 && c.back() == ']') {
    const size_t open = c.rfind('[');
    if (open != std::string_view::npos && open > 0 && open + 3 == c.size() &&
        c[open + 1] >= '0' && c[open + 1] <= '3') {
      *name = std::string(Trim(c.substr(0, open)));
      *axis = c[open + 1] - '0';
      return !name->empty();
    }
  }
  if (c.size() >= 3) {
    const char a = AsciiLower(c.back());
    const char sep = c[c.size() - 2];
    if ((a == 'x' || a == 'y' || a == 'z') &&
        (sep == '_' || sep == ' ' || sep == '.' || sep == '-' || sep == ':')) {
      *name = std::string(Trim(c.substr(0, c.size() - 2)));
      *axis = a - 'x';
      return !name->empty();
    }
  }
  return false;
}

char DetectDelimiter(std::string_view header) {
  if (header.find('\t') != std::string_view::npos) return '\t';
  if (header.find(',') != std::string_view::npos) return ',';
  if (header.find(';') != std::string_view::npos) return ';';
  return ',';
}

// "<number> Hz" or "<number>Hz" in a comment; 0 when there is none.
double RateInComment(std::string_view line) {
  const std::vector<std::string_view> tok = reader_util::SplitWhitespace(line);
  for (size_t i = 0; i < tok.size(); ++i) {
    std::string_view t = tok[i];
    while (!t.empty() &&
           (t.back() == ',' || t.back() == ';' || t.back() == ')')) {
      t.remove_suffix(1);
    }
    double v = 0.0;
    if (EqualsIgnoreCase(t, "hz") && i > 0 &&
        reader_util::ParseFiniteDouble(tok[i - 1], &v) && v > 0.0) {
      return v;
    }
    if (t.size() > 2 && EqualsIgnoreCase(t.substr(t.size() - 2), "hz") &&
        reader_util::ParseFiniteDouble(t.substr(0, t.size() - 2), &v) &&
        v > 0.0) {
      return v;
    }
  }
  return 0.0;
}

struct Column {
  size_t index;  // cell index in a row
  int marker;
  int axis;
};

class Parser {
 public:
  Parser(std::string_view text, std::string_view source)
      : lines_(text), source_(source), text_size_(text.size()) {}

  Parser(const Parser&) = delete;
  Parser& operator=(const Parser&) = delete;

  Status Parse(CsvData* out) {
    std::string_view raw;
    // Leading comments and blank lines.
    while (true) {
      if (!lines_.Next(&raw)) {
        return Error(std::max(1, lines_.line()),
                     "no header row (expected marker columns such as "
                     "NAME_x,NAME_y,NAME_z)");
      }
      const std::string_view t = Trim(raw);
      if (t.empty()) continue;
      if (t[0] == '#') {
        if (out->comment_rate == 0.0)
          out->comment_rate = RateInComment(t.substr(1));
        continue;
      }
      break;
    }
    out->delimiter = DetectDelimiter(raw);
    const std::vector<std::string> first = Split(raw, out->delimiter);
    static constexpr const char* kViconSections[] = {
        "trajectories", "devices", "model outputs", "joints", "segments"};
    for (const char* s : kViconSections) {
      if (EqualsIgnoreCase(Trim(first[0]), s)) {
        out->vicon = true;
        return ParseVicon(raw, out);
      }
    }
    return ParseTable(raw, lines_.line(), out);
  }

 private:
  Status Error(int line, const std::string& message) const {
    return Status::InvalidArgument(std::string(source_) + ":" +
                                   std::to_string(line) + ": " + message);
  }

  std::vector<std::string> Split(std::string_view line, char delim) const {
    return reader_util::SplitDelimited(line, delim, delim == ',');
  }

  Status ParseTable(std::string_view header, int header_line, CsvData* out) {
    const std::vector<std::string> cells = Split(header, out->delimiter);
    std::vector<std::string> names;
    std::map<std::string, int> marker_of;
    std::vector<std::array<int, 3>> seen;  // column per axis, -1 = none
    std::vector<Column> columns;
    int time_col = -1;
    for (size_t c = 0; c < cells.size(); ++c) {
      const std::string_view cell = Trim(cells[c]);
      if (cell.empty()) continue;
      if (IsTimeColumn(cell)) {
        if (time_col < 0) time_col = static_cast<int>(c);
        continue;
      }
      if (IsFrameColumn(cell)) continue;
      std::string name;
      int axis = 0;
      if (!SplitCoordinate(cell, &name, &axis) || axis > 2) continue;
      auto [it, inserted] =
          marker_of.emplace(name, static_cast<int>(names.size()));
      if (inserted) {
        names.push_back(name);
        seen.push_back({-1, -1, -1});
      }
      std::array<int, 3>& s = seen[static_cast<size_t>(it->second)];
      if (s[axis] >= 0) {
        return Error(header_line, "column " + std::to_string(c + 1) + ": " +
                                      Quote(cell) + " repeats column " +
                                      std::to_string(s[axis] + 1));
      }
      s[axis] = static_cast<int>(c);
      columns.push_back(Column{c, it->second, axis});
    }
    if (names.empty()) {
      return Error(header_line,
                   "no marker columns in the header row (expected "
                   "NAME_x,NAME_y,NAME_z or NAME[0],NAME[1],NAME[2]), got " +
                       Quote(Trim(header)));
    }
    for (size_t m = 0; m < names.size(); ++m) {
      for (int a = 0; a < 3; ++a) {
        if (seen[m][a] < 0) {
          return Error(header_line,
                       "marker " + Quote(names[m]) + " has no " +
                           std::string(1, static_cast<char>('x' + a)) +
                           " column");
        }
      }
    }
    return ParseRows(names, columns, time_col, /*vicon=*/false, out);
  }

  Status ParseVicon(std::string_view first, CsvData* out) {
    // Find the Trajectories section (it may follow a Devices section).
    std::string_view raw = first;
    while (!EqualsIgnoreCase(Trim(Split(raw, out->delimiter)[0]),
                             "trajectories")) {
      if (!lines_.Next(&raw)) {
        return Error(std::max(1, lines_.line()),
                     "Vicon CSV without a Trajectories section");
      }
    }
    const int section_line = lines_.line();
    std::string_view rate_line, name_line, axis_line, units_line;
    if (!lines_.Next(&rate_line) || !lines_.Next(&name_line) ||
        !lines_.Next(&axis_line)) {
      return Error(section_line,
                   "Trajectories section without its rate, "
                   "marker-name and X/Y/Z lines");
    }
    const int axis_line_number = lines_.line();
    double rate = 0.0;
    const std::vector<std::string> rate_cells =
        Split(rate_line, out->delimiter);
    if (!reader_util::ParseFiniteDouble(Trim(rate_cells[0]), &rate) ||
        !(rate > 0.0)) {
      return Error(section_line + 1,
                   "expected the frame rate after "
                   "'Trajectories', got " +
                       Quote(Trim(rate_cells[0])));
    }
    out->stated_rate = rate;
    const std::vector<std::string> name_cells =
        Split(name_line, out->delimiter);
    const std::vector<std::string> axis_cells =
        Split(axis_line, out->delimiter);
    std::vector<std::string> names;
    std::vector<Column> columns;
    for (size_t c = 0; c + 2 < axis_cells.size(); ++c) {
      if (EqualsIgnoreCase(Trim(axis_cells[c]), "x") &&
          EqualsIgnoreCase(Trim(axis_cells[c + 1]), "y") &&
          EqualsIgnoreCase(Trim(axis_cells[c + 2]), "z")) {
        std::string name =
            c < name_cells.size() ? std::string(Trim(name_cells[c])) : "";
        if (name.empty()) name = "marker" + std::to_string(names.size() + 1);
        const int m = static_cast<int>(names.size());
        names.push_back(std::move(name));
        for (int a = 0; a < 3; ++a)
          columns.push_back(Column{c + static_cast<size_t>(a), m, a});
        c += 2;
      }
    }
    if (names.empty()) {
      return Error(axis_line_number,
                   "no X,Y,Z columns in the Trajectories "
                   "header");
    }
    // The units row is optional: it is there when its first coordinate
    // cell is not a number.
    size_t probe = columns[0].index;
    if (lines_.Next(&units_line)) {
      const std::vector<std::string> u = Split(units_line, out->delimiter);
      double v = 0.0;
      if (probe < u.size() && !Trim(u[probe]).empty() &&
          !reader_util::ParseFiniteDouble(Trim(u[probe]), &v)) {
        out->units = std::string(Trim(u[probe]));
      } else {
        pending_ = units_line;
        has_pending_ = true;
      }
    }
    return ParseRows(names, columns, -1, /*vicon=*/true, out);
  }

  Status ParseRows(std::vector<std::string> names,
                   const std::vector<Column>& columns, int time_col, bool vicon,
                   CsvData* out) {
    const size_t nm = names.size();
    std::vector<double> values;  // row-major rows x 3*nm
    std::vector<double> times;
    std::string_view raw;
    size_t rows = 0;
    while (true) {
      if (has_pending_) {
        raw = pending_;
        has_pending_ = false;
      } else if (!lines_.Next(&raw)) {
        break;
      }
      const int line = lines_.line();
      if (reader_util::IsBlankRow(raw, out->delimiter)) {
        if (vicon && rows > 0) break;  // end of the Trajectories section
        continue;
      }
      const std::string_view t = Trim(raw);
      if (t[0] == '#') continue;
      const std::vector<std::string> cells = Split(raw, out->delimiter);
      // A wide header over many short rows must not become a huge matrix.
      if (static_cast<double>(values.size() + 3 * nm) >
          16.0 * static_cast<double>(text_size_) + (1 << 20)) {
        return Error(line, "table too sparse to hold in memory: " +
                               std::to_string(rows + 1) + " rows x " +
                               std::to_string(nm) + " markers from " +
                               std::to_string(text_size_) + " bytes");
      }
      values.resize(values.size() + 3 * nm, kNaN);
      double* row = values.data() + rows * 3 * nm;
      MOTIONDB_RETURN_IF_ERROR(
          ParseRowCells(cells, columns, time_col, line, row, &times));
      ++rows;
    }
    if (rows == 0) {
      return Error(std::max(1, lines_.line()), "no data rows after the header");
    }
    FinishTable(std::move(names), values, rows, out);
    out->times = std::move(times);
    return Status::OK();
  }

  // The coordinates of one row into row[] (3 per marker, NaN-filled) and
  // its time, when there is a time column, onto *times.
  Status ParseRowCells(const std::vector<std::string>& cells,
                       const std::vector<Column>& columns, int time_col,
                       int line, double* row, std::vector<double>* times) {
    for (const Column& col : columns) {
      if (col.index >= cells.size()) continue;
      const std::string_view cell = Trim(cells[col.index]);
      double v = kNaN;
      if (!cell.empty() && !reader_util::ParseDoubleOrNan(cell, &v)) {
        return Error(line, "column " + std::to_string(col.index + 1) +
                               ": bad number " + Quote(cell));
      }
      row[3 * col.marker + col.axis] = v;
    }
    if (time_col >= 0) {
      double v = kNaN;
      if (static_cast<size_t>(time_col) < cells.size()) {
        const std::string_view cell =
            Trim(cells[static_cast<size_t>(time_col)]);
        if (!cell.empty() && !reader_util::ParseDoubleOrNan(cell, &v)) {
          return Error(line, "column " + std::to_string(time_col + 1) +
                                 ": bad time " + Quote(cell));
        }
      }
      times->push_back(v);
    }
    return Status::OK();
  }

  // Unique names and the positions matrix (a point is all three
  // coordinates or missing) from row-major `values`.
  static void FinishTable(std::vector<std::string> names,
                          const std::vector<double>& values, size_t rows,
                          CsvData* out) {
    const size_t nm = names.size();
    std::map<std::string, int> seen;
    for (std::string& n : names) {
      const int k = ++seen[n];
      if (k > 1) n += "_" + std::to_string(k);
    }
    out->positions.resize(static_cast<Eigen::Index>(rows),
                          static_cast<Eigen::Index>(3 * nm));
    for (size_t r = 0; r < rows; ++r) {
      const double* row = values.data() + r * 3 * nm;
      for (size_t m = 0; m < nm; ++m) {
        const bool ok = std::isfinite(row[3 * m]) &&
                        std::isfinite(row[3 * m + 1]) &&
                        std::isfinite(row[3 * m + 2]);
        for (size_t a = 0; a < 3; ++a) {
          out->positions(static_cast<Eigen::Index>(r),
                         static_cast<Eigen::Index>(3 * m + a)) =
              ok ? row[3 * m + a] : kNaN;
        }
      }
    }
    out->names = std::move(names);
  }

  reader_util::LineReader lines_;
  std::string_view source_;
  size_t text_size_;
  std::string_view pending_;
  bool has_pending_ = false;
};

}  // namespace

Status ParseCsv(std::string_view text, std::string_view source_name,
                CsvData* csv) {
  CsvData out;
  Parser parser(reader_util::StripBom(text), source_name);
  MOTIONDB_RETURN_IF_ERROR(parser.Parse(&out));
  *csv = std::move(out);
  return Status::OK();
}

Status ReadCsv(std::string_view text, std::string_view source_name,
               const ReadOptions& options, Motion* motion) {
  if (!std::isfinite(options.unit_scale_mm)) {
    return Status::InvalidArgument(std::string(source_name) +
                                   ": unit_scale_mm must be finite");
  }
  CsvData csv;
  MOTIONDB_RETURN_IF_ERROR(ParseCsv(text, source_name, &csv));
  double fps = options.fps;
  if (!(fps > 0.0)) fps = csv.stated_rate;
  if (!(fps > 0.0)) fps = reader_util::RateFromTimes(csv.times);
  if (!(fps > 0.0)) fps = csv.comment_rate;
  if (!(fps > 0.0) || !std::isfinite(fps)) {
    return Status::InvalidArgument(
        std::string(source_name) +
        ": no frame rate (no time column and no '<rate> Hz' comment); pass "
        "one with ReadOptions::fps");
  }
  return reader_util::FinishMarkerTable(
      source_name, "csv", options.unit_scale_mm, csv.units, fps,
      std::move(csv.names), std::move(csv.positions), motion);
}

}  // namespace csv
}  // namespace motiondb
