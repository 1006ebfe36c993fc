#include "core/io/bvh_reader.h"
#include "core/io/reader_util.h"

#include <Eigen/Core>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace motiondb {
namespace bvh {

namespace {

// Whitespace-separated tokens with their 1-based line; '{' and '}' are
// tokens of their own even when glued to a word.
class Lexer {
 public:
  explicit Lexer(std::string_view text) : text_(text) {}

  Lexer(const Lexer&) = delete;
  Lexer& operator=(const Lexer&) = delete;

  // Returns false at the end of the text.
  bool Next(std::string_view* token, int* line) {
    while (pos_ < text_.size() && IsSpace(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= text_.size()) return false;
    const size_t start = pos_;
    if (text_[pos_] == '{' || text_[pos_] == '}') {
      ++pos_;
    } else {
      while (pos_ < text_.size() && !IsSpace(text_[pos_]) &&
             text_[pos_] != '{' && text_[pos_] != '}') {
        ++pos_;
      }
    }
    *token = text_.substr(start, pos_ - start);
    *line = line_;
    return true;
  }

  size_t pos() const { return pos_; }
  int line() const { return line_; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  int line_ = 1;
};

// Parses a whole token as a double ("+1", ".5", "-0.0", "1e3").
// Returns false on anything else, including "nan" and "inf".
bool ParseNumber(std::string_view token, double* value) {
  const char* p = token.data();
  const char* end = p + token.size();
  if (p != end && *p == '+') {
    ++p;
    if (p != end && *p == '-') return false;
  }
  if (p == end) return false;
  auto [ptr, ec] = std::from_chars(p, end, *value);
  return ec == std::errc() && ptr == end && std::isfinite(*value);
}

// Fast path for the plain decimals BVH writers emit ("-12.3456"): returns
// the end of the number, or nullptr to fall back to std::from_chars. Exact
// (bit-identical to strtod): with a mantissa <= 2^53 and at most 22
// fraction digits both operands of the one division are exact doubles, so
// IEEE division rounds the true decimal value correctly (Clinger's fast
// path).
inline const char* ParsePlainDecimal(const char* p, const char* end,
                                     double* value) {
  static constexpr double kPow10[] = {
      1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
      1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  bool negative = false;
  if (p < end && (*p == '-' || *p == '+')) {
    negative = *p == '-';
    ++p;
  }
  uint64_t mantissa = 0;
  int digits = 0;
  int fraction = 0;
  while (p < end && static_cast<unsigned>(*p - '0') < 10) {
    mantissa = mantissa * 10 + static_cast<unsigned>(*p - '0');
    ++digits;
    ++p;
  }
  if (p < end && *p == '.') {
    ++p;
    while (p < end && static_cast<unsigned>(*p - '0') < 10) {
      mantissa = mantissa * 10 + static_cast<unsigned>(*p - '0');
      ++digits;
      ++fraction;
      ++p;
    }
  }
  if (digits == 0 || digits > 19 || fraction > 22 ||
      mantissa > (uint64_t{1} << 53)) {
    return nullptr;
  }
  if (p < end && !IsSpace(*p)) return nullptr;  // exponent, junk, ...
  double v = static_cast<double>(mantissa);
  if (fraction > 0) v /= kPow10[fraction];
  *value = negative ? -v : v;
  return p;
}

bool ParseCount(std::string_view token, int64_t* value) {
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, *value);
  return ec == std::errc() && ptr == end && !token.empty();
}

bool EqualsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    const char x = a[i] >= 'A' && a[i] <= 'Z' ? a[i] - 'A' + 'a' : a[i];
    const char y = b[i] >= 'A' && b[i] <= 'Z' ? b[i] - 'A' + 'a' : b[i];
    if (x != y) return false;
  }
  return true;
}

bool ParseChannel(std::string_view token, Channel* channel) {
  static constexpr std::pair<const char*, Channel> kNames[] = {
      {"Xposition", Channel::kXposition}, {"Yposition", Channel::kYposition},
      {"Zposition", Channel::kZposition}, {"Xrotation", Channel::kXrotation},
      {"Yrotation", Channel::kYrotation}, {"Zrotation", Channel::kZrotation},
  };
  for (const auto& [name, value] : kNames) {
    if (EqualsIgnoreCase(token, name)) {
      *channel = value;
      return true;
    }
  }
  return false;
}

using reader_util::Quote;

class Parser {
 public:
  Parser(std::string_view text, std::string_view source_name)
      : text_(text), source_(source_name), lexer_(text) {}

  Parser(const Parser&) = delete;
  Parser& operator=(const Parser&) = delete;

  Status Parse(BvhData* out) {
    MOTIONDB_RETURN_IF_ERROR(ParseHierarchy(out));
    MOTIONDB_RETURN_IF_ERROR(ParseMotionHeader(out));
    return ParseFrames(out);
  }

 private:
  Status Error(int line, const std::string& message) const {
    return Status::InvalidArgument(std::string(source_) + ":" +
                                   std::to_string(line) + ": " + message);
  }

  // Next token or an "unexpected end of file" error naming `what`.
  Status Expect(const char* what, std::string_view* token, int* line) {
    if (!lexer_.Next(token, line)) {
      return Error(lexer_.line(),
                   std::string("unexpected end of file, expected ") + what);
    }
    return Status::OK();
  }

  // Reads `label` and ':' ("Frames:", "Frames :" or "Frames:42"), then
  // returns the value token after them.
  Status ExpectLabeled(std::string_view label, const std::string& missing,
                       std::string_view* value, int* line) {
    std::string_view token;
    if (!lexer_.Next(&token, line)) return Error(lexer_.line(), missing);
    if (token.substr(0, label.size()) != label) {
      return Error(*line, missing + ", got " + Quote(token));
    }
    token.remove_prefix(label.size());
    if (token.empty() && !lexer_.Next(&token, line)) {
      return Error(lexer_.line(), missing);
    }
    if (token.empty() || token[0] != ':') {
      return Error(*line, missing + ", got " + Quote(token));
    }
    token.remove_prefix(1);
    if (!token.empty()) {
      *value = token;
      return Status::OK();
    }
    return Expect("a value", value, line);
  }

  Status ExpectNumber(const char* what, double* value, int* line) {
    std::string_view token;
    MOTIONDB_RETURN_IF_ERROR(Expect(what, &token, line));
    if (!ParseNumber(token, value)) {
      return Error(*line,
                   std::string("expected ") + what + ", got " + Quote(token));
    }
    return Status::OK();
  }

  Status ParseHierarchy(BvhData* out) {
    std::string_view token;
    int line = 0;
    if (!lexer_.Next(&token, &line)) {
      return Error(1, "empty file, expected HIERARCHY");
    }
    if (token != "HIERARCHY") {
      return Error(line, "expected HIERARCHY, got " + Quote(token));
    }
    while (true) {
      MOTIONDB_RETURN_IF_ERROR(Expect("MOTION", &token, &line));
      if (token == "ROOT" || token == "JOINT" || token == "End") {
        MOTIONDB_RETURN_IF_ERROR(OpenJoint(token, line, out));
      } else if (token == "OFFSET") {
        MOTIONDB_RETURN_IF_ERROR(ParseOffset(line, out));
      } else if (token == "CHANNELS") {
        MOTIONDB_RETURN_IF_ERROR(ParseChannels(line, out));
      } else if (token == "}") {
        MOTIONDB_RETURN_IF_ERROR(CloseJoint(line, *out));
      } else if (token == "MOTION") {
        if (!open_.empty()) {
          const Joint& j = out->joints[open_.back()];
          return Error(line, "MOTION before '" + j.name + "' (line " +
                                 std::to_string(j.line) + ") is closed");
        }
        if (out->joints.empty()) return Error(line, "no ROOT before MOTION");
        return Status::OK();
      } else {
        return Error(line, "unknown keyword " + Quote(token));
      }
    }
  }

  // `keyword` (ROOT, JOINT or End) on `line`: reads the name and '{'.
  Status OpenJoint(std::string_view keyword, int line, BvhData* out) {
    std::vector<Joint>& joints = out->joints;
    const bool is_root = keyword == "ROOT";
    const bool is_end = keyword == "End";
    Joint joint;
    joint.line = line;
    if (is_root && !open_.empty()) {
      return Error(line,
                   "ROOT inside joint '" + joints[open_.back()].name + "'");
    }
    if (!is_root) {
      if (open_.empty()) {
        return Error(line, std::string(keyword) + " outside any ROOT");
      }
      if (joints[open_.back()].end_site) {
        return Error(line, std::string(keyword) + " inside an End Site");
      }
      joint.parent = open_.back();
    }
    std::string_view name;
    int name_line = 0;
    MOTIONDB_RETURN_IF_ERROR(Expect("a joint name", &name, &name_line));
    if (is_end) {
      if (name != "Site") {
        return Error(name_line,
                     "expected 'Site' after 'End', got " + Quote(name));
      }
      joint.end_site = true;
      joint.name = "End Site";
    } else {
      if (name == "{" || name == "}" || name_line != line) {
        return Error(line, std::string(keyword) + " without a name");
      }
      joint.name = std::string(name);
    }
    std::string_view brace;
    int brace_line = 0;
    MOTIONDB_RETURN_IF_ERROR(Expect("'{'", &brace, &brace_line));
    if (brace != "{") {
      return Error(brace_line, "expected '{', got " + Quote(brace));
    }
    open_.push_back(static_cast<int>(joints.size()));
    joints.push_back(std::move(joint));
    has_offset_.push_back(false);
    has_channels_.push_back(false);
    return Status::OK();
  }

  Status ParseOffset(int line, BvhData* out) {
    if (open_.empty()) return Error(line, "OFFSET outside any joint");
    const int j = open_.back();
    Joint& joint = out->joints[j];
    if (has_offset_[j]) {
      return Error(line, "second OFFSET for '" + joint.name + "'");
    }
    for (int k = 0; k < 3; ++k) {
      int value_line = 0;
      MOTIONDB_RETURN_IF_ERROR(
          ExpectNumber("an OFFSET value", &joint.offset[k], &value_line));
    }
    has_offset_[j] = true;
    return Status::OK();
  }

  Status ParseChannels(int line, BvhData* out) {
    if (open_.empty()) return Error(line, "CHANNELS outside any joint");
    const int j = open_.back();
    Joint& joint = out->joints[j];
    if (joint.end_site) return Error(line, "CHANNELS inside an End Site");
    if (has_channels_[j]) {
      return Error(line, "second CHANNELS for '" + joint.name + "'");
    }
    std::string_view count_token;
    int count_line = 0;
    MOTIONDB_RETURN_IF_ERROR(
        Expect("a channel count", &count_token, &count_line));
    int64_t count = 0;
    if (!ParseCount(count_token, &count) || count < 0 || count > 6) {
      return Error(count_line, "expected a channel count 0..6, got " +
                                   Quote(count_token));
    }
    joint.first_channel = out->num_channels;
    for (int64_t k = 0; k < count; ++k) {
      std::string_view name;
      int name_line = 0;
      MOTIONDB_RETURN_IF_ERROR(Expect("a channel name", &name, &name_line));
      Channel channel;
      if (!ParseChannel(name, &channel)) {
        return Error(name_line, "unknown channel " + Quote(name) +
                                    " (CHANNELS says " +
                                    std::to_string(count) + ")");
      }
      if (std::find(joint.channels.begin(), joint.channels.end(), channel) !=
          joint.channels.end()) {
        return Error(name_line, "duplicate channel " + Quote(name));
      }
      joint.channels.push_back(channel);
    }
    out->num_channels += static_cast<int>(count);
    has_channels_[j] = true;
    return Status::OK();
  }

  Status CloseJoint(int line, const BvhData& out) {
    if (open_.empty()) return Error(line, "unmatched '}'");
    const int j = open_.back();
    if (!has_offset_[j]) {
      const Joint& joint = out.joints[j];
      return Error(joint.line, "'" + joint.name + "' has no OFFSET");
    }
    open_.pop_back();
    return Status::OK();
  }

  Status ParseMotionHeader(BvhData* out) {
    std::string_view token;
    int line = 0;
    MOTIONDB_RETURN_IF_ERROR(
        ExpectLabeled("Frames", "expected 'Frames:'", &token, &line));
    int64_t frames = 0;
    if (!ParseCount(token, &frames) || frames < 0 ||
        frames > std::numeric_limits<int>::max()) {
      return Error(line, "expected a frame count, got " + Quote(token));
    }
    if (frames == 0) return Error(line, "no frames (Frames: 0)");
    out->frames = static_cast<int>(frames);

    if (!lexer_.Next(&token, &line) || token != "Frame") {
      return Error(lexer_.line(), "missing 'Frame Time:'");
    }
    MOTIONDB_RETURN_IF_ERROR(
        ExpectLabeled("Time", "missing 'Frame Time:'", &token, &line));
    double frame_time = 0.0;
    if (!ParseNumber(token, &frame_time)) {
      return Error(line,
                   "expected a frame time in seconds, got " + Quote(token));
    }
    if (frame_time <= 0.0) {
      return Error(line, "Frame Time must be > 0, got " + Quote(token));
    }
    out->frame_time = frame_time;
    data_line_ = line;
    return Status::OK();
  }

  // The numbers of one data row [q, eol) (q at its first non-space): the
  // first nch go to row[], *count is how many the line holds.
  Status ParseRow(const char* q, const char* eol, int line, int nch,
                  double* row, int* count) {
    while (q < eol) {
      double value = 0.0;
      const char* fast = ParsePlainDecimal(q, eol, &value);
      if (fast != nullptr) {
        if (*count < nch) row[*count] = value;
        ++*count;
        q = fast;
        while (q < eol && IsSpace(*q)) ++q;
        continue;
      }
      const char* start = q;
      if (*q == '+' && q + 1 < eol && q[1] != '-') ++q;
      auto [ptr, ec] = std::from_chars(q, eol, value);
      if (ec != std::errc() || (ptr < eol && !IsSpace(*ptr)) ||
          !std::isfinite(value)) {
        const char* tok_end = start;
        while (tok_end < eol && !IsSpace(*tok_end)) ++tok_end;
        const std::string_view tok(start, static_cast<size_t>(tok_end - start));
        if (ec == std::errc() && (ptr == eol || IsSpace(*ptr))) {
          return Error(line, "non-finite value " + Quote(tok));
        }
        if (ec == std::errc::result_out_of_range) {
          return Error(line, "value out of range " + Quote(tok));
        }
        return Error(line, "bad number " + Quote(tok));
      }
      if (*count < nch) row[*count] = value;
      ++*count;
      q = ptr;
      while (q < eol && IsSpace(*q)) ++q;
    }
    return Status::OK();
  }

  // One frame per line after the Frame Time line; blank lines are skipped.
  Status ParseFrames(BvhData* out) {
    const int nch = out->num_channels;
    const char* const text_end = text_.data() + text_.size();
    const char* p = text_.data() + lexer_.pos();
    // Rest of the Frame Time line.
    while (p < text_end && *p != '\n') {
      if (!IsSpace(*p)) {
        return Error(data_line_, "unexpected text after Frame Time");
      }
      ++p;
    }
    int line = data_line_;
    int last_row_line = data_line_;
    int rows = 0;
    // A row of nch values takes at least 2 * nch bytes, which bounds the
    // allocation whatever Frames: claims.
    const size_t remaining = static_cast<size_t>(text_end - p);
    size_t capacity = static_cast<size_t>(out->frames);
    if (nch > 0) {
      capacity =
          std::min(capacity, remaining / (2 * static_cast<size_t>(nch)) + 1);
    }
    out->values.assign(capacity * static_cast<size_t>(nch), 0.0);
    while (p < text_end) {
      ++p;  // '\n'
      ++line;
      const char* eol = static_cast<const char*>(
          std::memchr(p, '\n', static_cast<size_t>(text_end - p)));
      if (eol == nullptr) eol = text_end;
      const char* q = p;
      while (q < eol && IsSpace(*q)) ++q;
      if (q == eol) {
        p = eol;
        continue;
      }
      if (rows >= out->frames) {
        return Error(
            line, "more data rows than Frames: " + std::to_string(out->frames));
      }
      if (static_cast<size_t>(rows) >= capacity) {
        capacity = std::min<size_t>(out->frames, capacity * 2 + 1);
        out->values.resize(capacity * static_cast<size_t>(nch));
      }
      double* row = out->values.data() + static_cast<size_t>(rows) * nch;
      int count = 0;
      MOTIONDB_RETURN_IF_ERROR(ParseRow(q, eol, line, nch, row, &count));
      if (count != nch) {
        return Error(line, "expected " + std::to_string(nch) + " values, got " +
                               std::to_string(count));
      }
      ++rows;
      last_row_line = line;
      p = eol;
    }
    if (nch == 0) rows = out->frames;  // nothing to read per frame
    if (rows < out->frames) {
      return Error(last_row_line, "Frames: says " +
                                      std::to_string(out->frames) +
                                      " but the file has " +
                                      std::to_string(rows) + " data rows");
    }
    out->values.resize(static_cast<size_t>(rows) * nch);
    return Status::OK();
  }

  std::string_view text_;
  std::string_view source_;
  Lexer lexer_;
  // Hierarchy state, per joint in file order, and the joints whose '{' is
  // open, innermost last.
  std::vector<bool> has_offset_;
  std::vector<bool> has_channels_;
  std::vector<int> open_;
  int data_line_ = 0;  // line of "Frame Time:"
};

}  // namespace

Status ParseBvh(std::string_view text, std::string_view source_name,
                BvhData* bvh) {
  if (text.size() >= 3 && text.substr(0, 3) == "\xEF\xBB\xBF") {
    text.remove_prefix(3);  // UTF-8 byte order mark
  }
  BvhData out;
  Parser parser(text, source_name);
  MOTIONDB_RETURN_IF_ERROR(parser.Parse(&out));
  *bvh = std::move(out);
  return Status::OK();
}

}  // namespace bvh
}  // namespace motiondb
