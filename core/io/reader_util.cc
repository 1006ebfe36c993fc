#include "core/io/reader_util.h"

#include <charconv>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace motiondb {
namespace reader_util {

bool ParseFiniteDouble(std::string_view token, double* value) {
  const char* p = token.data();
  const char* end = p + token.size();
  if (p != end && *p == '+') {
    ++p;
    if (p != end && (*p == '-' || *p == '+')) return false;
  }
  if (p == end) return false;
  double v = 0.0;
  auto [ptr, ec] = std::from_chars(p, end, v);
  if (ec != std::errc() || ptr != end || !std::isfinite(v)) return false;
  *value = v;
  return true;
}

bool ParseDoubleOrNan(std::string_view token, double* value) {
  if (ParseFiniteDouble(token, value)) return true;
  std::string_view t = token;
  if (!t.empty() && (t[0] == '-' || t[0] == '+')) t.remove_prefix(1);
  if (EqualsIgnoreCase(t, "nan") || EqualsIgnoreCase(t, "1.#qnan") ||
      EqualsIgnoreCase(t, "-1.#ind")) {
    *value = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  return false;
}

bool ParseInt64(std::string_view token, int64_t* value) {
  const char* p = token.data();
  const char* end = p + token.size();
  if (p != end && *p == '+') ++p;
  if (p == end) return false;
  int64_t v = 0;
  auto [ptr, ec] = std::from_chars(p, end, v);
  if (ec != std::errc() || ptr != end) return false;
  *value = v;
  return true;
}

std::vector<std::string_view> SplitWhitespace(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && IsSpace(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !IsSpace(line[i])) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

std::string Quote(std::string_view s) {
  constexpr size_t kMax = 40;
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out = "'";
  for (size_t i = 0; i < s.size() && i < kMax; ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f) {
      out.push_back(static_cast<char>(c));
    } else {
      out.append("\\x");
      out.push_back(kHex[c >> 4]);
      out.push_back(kHex[c & 0xf]);
    }
  }
  if (s.size() > kMax) out.append("...");
  out.push_back('\'');
  return out;
}

LineReader::LineReader(std::string_view text) : text_(text) {}

bool LineReader::Next(std::string_view* line) {
  if (pos_ >= text_.size()) return false;
  size_t end = pos_;
  while (end < text_.size() && text_[end] != '\n' && text_[end] != '\r') {
    ++end;
  }
  *line = text_.substr(pos_, end - pos_);
  if (end < text_.size()) {
    if (text_[end] == '\r' && end + 1 < text_.size() &&
        text_[end + 1] == '\n') {
      ++end;
    }
    ++end;
  }
  pos_ = end;
  ++line_;
  return true;
}

std::string_view StripBom(std::string_view text) {
  if (text.size() >= 3 && text.substr(0, 3) == "\xEF\xBB\xBF") {
    text.remove_prefix(3);
  }
  return text;
}

std::vector<std::string> SplitDelimited(std::string_view line, char delimiter,
                                        bool quotes) {
  std::vector<std::string> cells;
  std::string cur;
  bool in_quotes = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (in_quotes) {
      if (c == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          cur.push_back('"');
          ++i;
        } else {
          in_quotes = false;
        }
      } else {
        cur.push_back(c);
      }
    } else if (c == delimiter) {
      cells.push_back(std::move(cur));
      cur.clear();
    } else if (quotes && c == '"' && Trim(cur).empty()) {
      cur.clear();
      in_quotes = true;
    } else {
      cur.push_back(c);
    }
  }
  cells.push_back(std::move(cur));
  return cells;
}

bool IsBlankRow(std::string_view line, char delimiter) {
  for (char c : line) {
    if (c != delimiter && !IsSpace(c)) return false;
  }
  return true;
}

double LengthUnitToMm(std::string_view raw) {
  const std::string units = ToLower(Trim(raw));
  if (units.empty()) return 0.0;
  auto prefix_of = [&](const char* word) {
    return units.size() >= 3 &&
           std::string_view(word).substr(0, units.size()) == units;
  };
  if (units == "mm" || prefix_of("millimeters") || prefix_of("millimetres")) {
    return 1.0;
  }
  if (units == "cm" || prefix_of("centimeters") || prefix_of("centimetres")) {
    return 10.0;
  }
  if (units == "dm") return 100.0;
  if (units == "m" || prefix_of("meters") || prefix_of("metres")) return 1000.0;
  if (units == "in" || units == "inch" || units == "inches") return 25.4;
  return 0.0;
}

double InferMarkerUnitMm(const double* values, size_t count) {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (size_t i = 0; i < count; ++i) {
    const double v = values[i];
    if (std::isfinite(v)) {
      if (v < lo) lo = v;
      if (v > hi) hi = v;
    }
  }
  return hi >= lo && hi - lo < 20.0 ? 1000.0 : 1.0;
}

double SnapRate(double fps) {
  const double rounded = std::round(fps);
  return std::fabs(fps - rounded) < 0.01 ? rounded : fps;
}

double RateFromTimes(const std::vector<double>& times) {
  size_t first = 0;
  while (first < times.size() && !std::isfinite(times[first])) ++first;
  size_t last = times.size();
  while (last > first && !std::isfinite(times[last - 1])) --last;
  if (last - first < 2) return 0.0;
  const double span = times[last - 1] - times[first];
  if (!(span > 0.0)) return 0.0;
  return static_cast<double>(last - 1 - first) / span;
}

Status FinishMarkerTable(std::string_view source_name, const char* format,
                         double unit_scale_mm, std::string_view units,
                         double fps, std::vector<std::string> names,
                         Eigen::MatrixXd positions, Motion* motion) {
  double scale = unit_scale_mm;
  if (!(scale > 0.0)) scale = LengthUnitToMm(units);
  if (!(scale > 0.0)) {
    scale = InferMarkerUnitMm(positions.data(),
                              static_cast<size_t>(positions.size()));
  }
  motion->source_format = format;
  motion->fps = SnapRate(fps);
  motion->point_names = std::move(names);
  motion->positions = std::move(positions);
  if (scale != 1.0) motion->positions *= scale;
  if (motion->positions.array().isInf().any()) {
    return Status::InvalidArgument(std::string(source_name) +
                                   ": coordinates overflow in millimetres");
  }
  AssignBodyParts(motion);
  return Status::OK();
}

}  // namespace reader_util
}  // namespace motiondb
