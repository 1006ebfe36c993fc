#include "index/blob_codec.h"

#include <lz4.h>

#include <cmath>
#include <cstdint>
#include <cstring>

namespace motiondb {

namespace {

// Little-endian regardless of the host.
void PutU32(uint32_t v, std::string* out) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void PutU64(uint64_t v, std::string* out) {
  for (int i = 0; i < 8; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
uint32_t GetU32(const char* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}
uint64_t GetU64(const char* p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}
void PutF64(double d, std::string* out) {
  uint64_t bits;
  std::memcpy(&bits, &d, sizeof(bits));
  PutU64(bits, out);
}
double GetF64(const char* p) {
  uint64_t bits = GetU64(p);
  double d;
  std::memcpy(&d, &bits, sizeof(d));
  return d;
}
void PutF32(float f, std::string* out) {
  uint32_t bits;
  std::memcpy(&bits, &f, sizeof(bits));
  PutU32(bits, out);
}
float GetF32(const char* p) {
  uint32_t bits = GetU32(p);
  float f;
  std::memcpy(&f, &bits, sizeof(f));
  return f;
}

void AppendUtf8(uint32_t cp, std::string* out) {
  if (cp < 0x80) {
    out->push_back(static_cast<char>(cp));
  } else if (cp < 0x800) {
    out->push_back(static_cast<char>(0xc0 | (cp >> 6)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3f)));
  } else if (cp < 0x10000) {
    out->push_back(static_cast<char>(0xe0 | (cp >> 12)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3f)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3f)));
  } else {
    out->push_back(static_cast<char>(0xf0 | (cp >> 18)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3f)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3f)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3f)));
  }
}

constexpr uint32_t kPositionsMagic = 0x5042444d;  // "MDBP"
constexpr uint32_t kPositionsVersion = 1;
constexpr uint64_t kMissing = 1;  // odd: a missing sample; even: 2 * zigzag

void PutVarint(uint64_t v, std::string* out) {
  while (v >= 0x80) {
    out->push_back(static_cast<char>((v & 0x7f) | 0x80));
    v >>= 7;
  }
  out->push_back(static_cast<char>(v));
}
bool GetVarint(const std::string& s, size_t* at, uint64_t* v) {
  *v = 0;
  for (int shift = 0; shift < 64 && *at < s.size(); shift += 7) {
    const uint8_t b = static_cast<uint8_t>(s[(*at)++]);
    *v |= static_cast<uint64_t>(b & 0x7f) << shift;
    if ((b & 0x80) == 0) return true;
  }
  return false;
}

// One coordinate as varints of its quantised second differences.
std::string CoordinateStream(const Eigen::MatrixXd& x, int col) {
  std::string out;
  int64_t q1 = 0, q2 = 0;
  int seen = 0;
  for (int r = 0; r < x.rows(); ++r) {
    const double v = x(r, col);
    if (std::isnan(v)) {
      PutVarint(kMissing, &out);
      continue;
    }
    const int64_t q = std::llround(v / kPositionQuantumMm);
    const int64_t predicted = seen >= 2 ? 2 * q1 - q2 : (seen == 1 ? q1 : 0);
    const int64_t d = q - predicted;
    PutVarint((static_cast<uint64_t>(d) << 1 ^ static_cast<uint64_t>(d >> 63)) << 1, &out);
    q2 = q1;
    q1 = q;
    ++seen;
  }
  return out;
}

Status DecodeCoordinate(const std::string& raw, const std::string& what, int col,
                        Eigen::MatrixXd* x) {
  size_t at = 0;
  int64_t q1 = 0, q2 = 0;
  int seen = 0;
  for (int r = 0; r < x->rows(); ++r) {
    uint64_t v = 0;
    if (!GetVarint(raw, &at, &v))
      return Status::Corruption(what + ": coordinate " + std::to_string(col) + " ends at sample " +
                                std::to_string(r));
    if (v == kMissing) {
      (*x)(r, col) = std::nan("");
      continue;
    }
    const uint64_t z = v >> 1;
    const int64_t d = static_cast<int64_t>(z >> 1) ^ -static_cast<int64_t>(z & 1);
    const int64_t predicted = seen >= 2 ? 2 * q1 - q2 : (seen == 1 ? q1 : 0);
    const int64_t q = predicted + d;
    (*x)(r, col) = static_cast<double>(q) * kPositionQuantumMm;
    q2 = q1;
    q1 = q;
    ++seen;
  }
  if (at != raw.size())
    return Status::Corruption(what + ": coordinate " + std::to_string(col) + " has trailing bytes");
  return Status::OK();
}

}  // namespace

Status EncodePositions(const Eigen::MatrixXd& x, std::string* blob) {
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double v = x.data()[i];
    if (std::isinf(v) || (!std::isnan(v) && std::fabs(v) > 1e12))
      return Status::InvalidArgument("positions: sample " + std::to_string(i % x.rows()) +
                                     " of coordinate " + std::to_string(i / x.rows()) +
                                     " cannot be stored (" + std::to_string(v) + " mm)");
  }
  std::string out;
  PutU32(kPositionsMagic, &out);
  PutU32(kPositionsVersion, &out);
  PutU32(static_cast<uint32_t>(x.rows()), &out);
  PutU32(static_cast<uint32_t>(x.cols()), &out);
  for (int c = 0; c < x.cols(); ++c) {
    const std::string raw = CoordinateStream(x, c);
    if (raw.empty()) {  // no frames
      PutU32(0, &out);
      PutU32(0, &out);
      continue;
    }
    std::string packed(static_cast<size_t>(LZ4_compressBound(static_cast<int>(raw.size()))), '\0');
    const int n = LZ4_compress_default(raw.data(), packed.data(), static_cast<int>(raw.size()),
                                       static_cast<int>(packed.size()));
    if (n <= 0) return Status::Internal("positions: LZ4 could not compress coordinate " +
                                        std::to_string(c));
    PutU32(static_cast<uint32_t>(raw.size()), &out);
    PutU32(static_cast<uint32_t>(n), &out);
    out.append(packed.data(), static_cast<size_t>(n));
  }
  *blob = std::move(out);
  return Status::OK();
}

Status DecodePositions(const std::string& b, const std::string& what, Eigen::MatrixXd* x) {
  if (b.size() < 16 || GetU32(&b[0]) != kPositionsMagic)
    return Status::Corruption(what + " is not a positions blob");
  if (GetU32(&b[4]) != kPositionsVersion)
    return Status::Corruption(what + " has positions version " + std::to_string(GetU32(&b[4])));
  const uint32_t rows = GetU32(&b[8]), cols = GetU32(&b[12]);
  if (rows > (1u << 28) || cols > (1u << 20))
    return Status::Corruption(what + " claims " + std::to_string(rows) + " x " +
                              std::to_string(cols) + " positions");
  x->resize(rows, cols);
  size_t at = 16;
  for (uint32_t c = 0; c < cols; ++c) {
    if (b.size() - at < 8) return Status::Corruption(what + ": coordinate " + std::to_string(c) +
                                                     " is missing");
    const uint32_t raw_size = GetU32(&b[at]), packed = GetU32(&b[at + 4]);
    at += 8;
    if (rows == 0 && raw_size == 0 && packed == 0) continue;
    // A sample takes 1..10 varint bytes.
    if (packed > b.size() - at || raw_size > 10ull * rows || raw_size < rows)
      return Status::Corruption(what + ": coordinate " + std::to_string(c) + " is truncated");
    std::string raw(raw_size, '\0');
    const int n = LZ4_decompress_safe(&b[at], raw.data(), static_cast<int>(packed),
                                      static_cast<int>(raw_size));
    if (n != static_cast<int>(raw_size))
      return Status::Corruption(what + ": coordinate " + std::to_string(c) + " does not unpack");
    at += packed;
    MOTIONDB_RETURN_IF_ERROR(DecodeCoordinate(raw, what, static_cast<int>(c), x));
  }
  if (at != b.size()) return Status::Corruption(what + " has trailing bytes");
  return Status::OK();
}

std::string EncodeDoubles(const std::vector<double>& v) {
  std::string out;
  out.reserve(v.size() * 8);
  for (double d : v) PutF64(d, &out);
  return out;
}
std::string EncodeFloats(const std::vector<float>& v) {
  std::string out;
  out.reserve(v.size() * 4);
  for (float f : v) PutF32(f, &out);
  return out;
}
std::string EncodeInts(const std::vector<int>& v) {
  std::string out;
  out.reserve(v.size() * 4);
  for (int i : v) PutU32(static_cast<uint32_t>(i), &out);
  return out;
}
std::string EncodeMatrix(const Eigen::MatrixXd& m) {
  std::string out;
  out.reserve(8 + static_cast<size_t>(m.size()) * 8);
  PutU32(static_cast<uint32_t>(m.rows()), &out);
  PutU32(static_cast<uint32_t>(m.cols()), &out);
  const double* data = m.data();  // column-major
  for (Eigen::Index i = 0; i < m.size(); ++i) PutF64(data[i], &out);
  return out;
}

Status DecodeDoubles(const std::string& b, const std::string& what,
                     std::vector<double>* v) {
  if (b.size() % 8 != 0)
    return Status::Corruption(what + " blob has " + std::to_string(b.size()) +
                              " bytes, not a multiple of 8");
  v->resize(b.size() / 8);
  for (size_t i = 0; i < v->size(); ++i) (*v)[i] = GetF64(&b[i * 8]);
  return Status::OK();
}
Status DecodeFloats(const std::string& b, const std::string& what,
                    std::vector<float>* v) {
  if (b.size() % 4 != 0)
    return Status::Corruption(what + " blob has " + std::to_string(b.size()) +
                              " bytes, not a multiple of 4");
  v->resize(b.size() / 4);
  for (size_t i = 0; i < v->size(); ++i) (*v)[i] = GetF32(&b[i * 4]);
  return Status::OK();
}
Status DecodeInts(const std::string& b, const std::string& what,
                  std::vector<int>* v) {
  if (b.size() % 4 != 0)
    return Status::Corruption(what + " blob has " + std::to_string(b.size()) +
                              " bytes, not a multiple of 4");
  v->resize(b.size() / 4);
  for (size_t i = 0; i < v->size(); ++i)
    (*v)[i] = static_cast<int32_t>(GetU32(&b[i * 4]));
  return Status::OK();
}
Status DecodeMatrix(const std::string& b, const std::string& what,
                    Eigen::MatrixXd* m) {
  if (b.size() < 8)
    return Status::Corruption(what + " blob has " + std::to_string(b.size()) +
                              " bytes, shorter than its 8-byte header");
  const int64_t rows = static_cast<int32_t>(GetU32(&b[0]));
  const int64_t cols = static_cast<int32_t>(GetU32(&b[4]));
  if (rows < 0 || cols < 0 ||
      b.size() - 8 != static_cast<uint64_t>(rows) * static_cast<uint64_t>(cols) * 8) {
    return Status::Corruption(what + " blob has " + std::to_string(b.size()) +
                              " bytes, expected 8 + 8 * " +
                              std::to_string(rows) + " * " +
                              std::to_string(cols));
  }
  m->resize(rows, cols);
  double* data = m->data();
  for (int64_t i = 0; i < rows * cols; ++i) data[i] = GetF64(&b[8 + i * 8]);
  return Status::OK();
}

std::string EncodeNames(const std::vector<std::string>& names) {
  static const char kHex[] = "0123456789abcdef";
  std::string out = "[";
  for (size_t i = 0; i < names.size(); ++i) {
    if (i) out += ',';
    out += '"';
    for (unsigned char c : names[i]) {
      switch (c) {
        case '"': out += "\\\""; break;
        case '\\': out += "\\\\"; break;
        case '\n': out += "\\n"; break;
        case '\r': out += "\\r"; break;
        case '\t': out += "\\t"; break;
        default:
          if (c < 0x20 || c == 0x7f) {
            out += "\\u00";
            out += kHex[c >> 4];
            out += kHex[c & 0xf];
          } else {
            out += static_cast<char>(c);
          }
      }
    }
    out += '"';
  }
  out += ']';
  return out;
}

namespace {

// A recursive-descent reader of one JSON array of strings; errors name the
// byte offset where parsing stopped.
class NameListParser {
 public:
  NameListParser(const std::string& s, const std::string& what) : s_(s), what_(what) {}

  Status Parse(std::vector<std::string>* names) {
    SkipWhitespace();
    if (i_ >= s_.size() || s_[i_] != '[') return Bad("expected '['");
    ++i_;
    SkipWhitespace();
    if (i_ < s_.size() && s_[i_] == ']') {
      ++i_;
    } else {
      for (;;) {
        SkipWhitespace();
        std::string name;
        MOTIONDB_RETURN_IF_ERROR(ParseString(&name));
        names->push_back(std::move(name));
        SkipWhitespace();
        if (i_ < s_.size() && s_[i_] == ',') {
          ++i_;
          continue;
        }
        if (i_ < s_.size() && s_[i_] == ']') {
          ++i_;
          break;
        }
        return Bad("expected ',' or ']'");
      }
    }
    SkipWhitespace();
    if (i_ != s_.size()) return Bad("trailing bytes");
    return Status::OK();
  }

 private:
  Status Bad(const std::string& why) const {
    return Status::Corruption(what_ + " is not a JSON array of strings (" + why +
                              " at byte " + std::to_string(i_) + ")");
  }

  void SkipWhitespace() {
    while (i_ < s_.size() &&
           (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\r' || s_[i_] == '\t'))
      ++i_;
  }

  bool Hex4(uint32_t* v) {
    if (i_ + 4 > s_.size()) return false;
    *v = 0;
    for (int k = 0; k < 4; ++k) {
      const char c = s_[i_ + k];
      *v <<= 4;
      if (c >= '0' && c <= '9') *v |= static_cast<uint32_t>(c - '0');
      else if (c >= 'a' && c <= 'f') *v |= static_cast<uint32_t>(c - 'a' + 10);
      else if (c >= 'A' && c <= 'F') *v |= static_cast<uint32_t>(c - 'A' + 10);
      else return false;
    }
    i_ += 4;
    return true;
  }

  // After the 'u' of an escape: one code point, joining a surrogate pair when the low half
  // follows (a lone half is encoded as it is).
  Status ParseUnicodeEscape(std::string* name) {
    uint32_t cp = 0;
    if (!Hex4(&cp)) return Bad("bad \\u escape");
    if (cp >= 0xd800 && cp < 0xdc00 && i_ + 6 <= s_.size() && s_[i_] == '\\' &&
        s_[i_ + 1] == 'u') {
      const size_t save = i_;
      i_ += 2;
      uint32_t lo = 0;
      if (Hex4(&lo) && lo >= 0xdc00 && lo < 0xe000) {
        cp = 0x10000 + ((cp - 0xd800) << 10) + (lo - 0xdc00);
      } else {
        i_ = save;
      }
    }
    AppendUtf8(cp, name);
    return Status::OK();
  }

  // After a backslash.
  Status ParseEscape(std::string* name) {
    if (i_ >= s_.size()) return Bad("unterminated escape");
    switch (s_[i_++]) {
      case '"': name->push_back('"'); break;
      case '\\': name->push_back('\\'); break;
      case '/': name->push_back('/'); break;
      case 'b': name->push_back('\b'); break;
      case 'f': name->push_back('\f'); break;
      case 'n': name->push_back('\n'); break;
      case 'r': name->push_back('\r'); break;
      case 't': name->push_back('\t'); break;
      case 'u': return ParseUnicodeEscape(name);
      default: return Bad("bad escape");
    }
    return Status::OK();
  }

  Status ParseString(std::string* name) {
    if (i_ >= s_.size() || s_[i_] != '"') return Bad("expected '\"'");
    ++i_;
    for (;;) {
      if (i_ >= s_.size()) return Bad("unterminated string");
      const char c = s_[i_++];
      if (c == '"') return Status::OK();
      if (c == '\\') {
        MOTIONDB_RETURN_IF_ERROR(ParseEscape(name));
      } else {
        name->push_back(c);
      }
    }
  }

  const std::string& s_;
  const std::string& what_;
  size_t i_ = 0;
};

}  // namespace

Status DecodeNames(const std::string& s, const std::string& what,
                   std::vector<std::string>* names) {
  names->clear();
  return NameListParser(s, what).Parse(names);
}

}  // namespace motiondb
