#include "core/io/c3d_reader.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/io/reader_util.h"

namespace motiondb {
namespace c3d {

namespace {

constexpr size_t kBlock = 512;
constexpr unsigned char kKey = 0x50;

const unsigned char* U8(std::string_view bytes, size_t offset) {
  return reinterpret_cast<const unsigned char*>(bytes.data()) + offset;
}

std::string Hex2(unsigned v) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out = "0x";
  out.push_back(kHex[(v >> 4) & 0xf]);
  out.push_back(kHex[v & 0xf]);
  return out;
}

// Reads the little/big-endian int16 at p.
int16_t DecodeInt16(const unsigned char* p, Processor processor) {
  const uint16_t v = processor == Processor::kMips
                         ? static_cast<uint16_t>((p[0] << 8) | p[1])
                         : static_cast<uint16_t>(p[0] | (p[1] << 8));
  return static_cast<int16_t>(v);
}

uint16_t DecodeUint16(const unsigned char* p, Processor processor) {
  return static_cast<uint16_t>(DecodeInt16(p, processor));
}

bool IsKnownProcessor(unsigned v) { return v >= 84 && v <= 86; }

class ErrorMaker {
 public:
  explicit ErrorMaker(std::string_view source) : source_(source) {}
  Status operator()(size_t offset, const std::string& message) const {
    return Status::InvalidArgument(std::string(source_) + ": byte " +
                                   std::to_string(offset) + ": " + message);
  }
  Status operator()(const std::string& message) const {
    return Status::InvalidArgument(std::string(source_) + ": " + message);
  }

 private:
  std::string_view source_;
};

std::string Upper(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  }
  return out;
}

// Reads every group and parameter. Returns an error only for problems that
// leave nothing usable; a broken record ends the section with a warning.
void ParseParameters(std::string_view bytes, size_t section, C3dData* out) {
  struct RawParam {
    int group_id;
    Parameter p;
  };
  std::map<int, std::string> groups;
  std::vector<RawParam> raw;
  size_t pos = section + 4;
  const size_t end = bytes.size();
  auto warn = [&](size_t at, const std::string& what) {
    out->parameter_warning = "byte " + std::to_string(at) + ": " + what +
                             "; parameters from there on are ignored";
  };
  const Processor proc = out->processor;
  while (true) {
    if (pos + 2 > end) {
      warn(pos, "parameter section runs past the end of the file");
      break;
    }
    const int8_t name_len = static_cast<int8_t>(bytes[pos]);
    const int8_t id = static_cast<int8_t>(bytes[pos + 1]);
    if (name_len == 0) break;  // the normal end marker
    if (id == 0) {
      warn(pos, "record with group id 0");
      break;
    }
    const size_t len = static_cast<size_t>(name_len < 0 ? -name_len : name_len);
    const size_t link_at = pos + 2 + len;
    if (link_at + 2 > end) {
      warn(pos, "record name runs past the end of the file");
      break;
    }
    const std::string name = Upper(bytes.substr(pos + 2, len));
    const int16_t link = DecodeInt16(U8(bytes, link_at), proc);
    if (id < 0) {
      groups[-id] = name;
    } else {
      size_t q = link_at + 2;
      if (q + 2 > end) {
        warn(pos, "parameter " + name + " runs past the end of the file");
        break;
      }
      RawParam rp;
      rp.group_id = id;
      rp.p.name = name;
      rp.p.offset = pos;
      rp.p.type = static_cast<int8_t>(bytes[q]);
      const int ndims = static_cast<unsigned char>(bytes[q + 1]);
      q += 2;
      if (rp.p.type != -1 && rp.p.type != 1 && rp.p.type != 2 &&
          rp.p.type != 4) {
        warn(pos, "parameter " + name + " has unknown data type " +
                      std::to_string(rp.p.type));
        break;
      }
      if (q + static_cast<size_t>(ndims) > end) {
        warn(pos, "parameter " + name +
                      " dimensions run past the end of "
                      "the file");
        break;
      }
      uint64_t count = 1;
      for (int d = 0; d < ndims; ++d) {
        const int dim = static_cast<unsigned char>(bytes[q + d]);
        rp.p.dims.push_back(dim);
        count *= static_cast<uint64_t>(dim);
      }
      q += static_cast<size_t>(ndims);
      const uint64_t size =
          count * static_cast<uint64_t>(rp.p.type < 0 ? 1 : rp.p.type);
      if (size > end - q) {
        warn(pos, "parameter " + name +
                      " data runs past the end of the "
                      "file");
        break;
      }
      rp.p.data = std::string(bytes.substr(q, static_cast<size_t>(size)));
      raw.push_back(std::move(rp));
    }
    if (link == 0) break;  // last record
    if (link < 0) {
      warn(link_at,
           "record link " + std::to_string(link) + " points backwards");
      break;
    }
    pos = link_at + static_cast<size_t>(link);
  }
  for (RawParam& rp : raw) {
    auto it = groups.find(rp.group_id);
    rp.p.group =
        it == groups.end() ? "GROUP" + std::to_string(rp.group_id) : it->second;
    out->parameters.push_back(std::move(rp.p));
  }
}

// Number of values in a parameter.
size_t ValueCount(const Parameter& p) {
  const size_t width = p.type < 0 ? 1 : static_cast<size_t>(p.type);
  return p.data.size() / width;
}

// Value i of a numeric parameter as a double (int16 as signed).
bool NumberAt(const Parameter& p, size_t i, Processor proc, double* v) {
  if (i >= ValueCount(p)) return false;
  const unsigned char* d =
      reinterpret_cast<const unsigned char*>(p.data.data());
  switch (p.type) {
    case 1:
      *v = d[i];
      return true;
    case 2:
      *v = DecodeInt16(d + 2 * i, proc);
      return true;
    case 4:
      *v = DecodeFloat(d + 4 * i, proc);
      return std::isfinite(*v);
    default:
      return false;
  }
}

// A count stored as int16 (values above 32767 wrap negative: read them as
// unsigned), byte or float. Returns false when missing or not a count.
bool CountParam(const C3dData& c, std::string_view group, std::string_view name,
                int64_t* value) {
  const Parameter* p = c.Find(group, name);
  double v = 0.0;
  if (p == nullptr || !NumberAt(*p, 0, c.processor, &v)) return false;
  if (p->type == 2 && v < 0) v += 65536.0;
  if (!(v >= 0.0) || v > 1e12) return false;
  *value = static_cast<int64_t>(std::llround(v));
  return true;
}

bool FloatParam(const C3dData& c, std::string_view group, std::string_view name,
                double* value) {
  const Parameter* p = c.Find(group, name);
  return p != nullptr && NumberAt(*p, 0, c.processor, value);
}

// The strings of a char parameter: dims[0] is the string length, the
// product of the other dims the count. Trailing spaces/NULs trimmed.
std::vector<std::string> Strings(const Parameter& p) {
  std::vector<std::string> out;
  if (p.type != -1) return out;
  const size_t len =
      p.dims.empty() ? p.data.size() : static_cast<size_t>(p.dims[0]);
  if (len == 0) return out;
  for (size_t at = 0; at + len <= p.data.size(); at += len) {
    std::string s = p.data.substr(at, len);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
    size_t start = 0;
    while (start < s.size() && s[start] == ' ') ++start;
    out.push_back(s.substr(start));
  }
  return out;
}

struct Layout {
  size_t data_offset;
  int64_t frames;
  int64_t points;
  bool float_storage;
  int64_t analog;
  uint64_t frame_bytes() const {
    return static_cast<uint64_t>(4 * points + analog) * (float_storage ? 4 : 2);
  }
  uint64_t needed() const {
    return data_offset + static_cast<uint64_t>(frames) * frame_bytes();
  }
};

// Adds x once. Counts beyond `limit` cannot describe a real file (and
// would overflow the size arithmetic of Layout): they are skipped.
void AddUnique(std::vector<int64_t>* v, int64_t x, int64_t limit) {
  if (x < 0 || x > limit) return;
  if (std::find(v->begin(), v->end(), x) == v->end()) v->push_back(x);
}

// Bounds on layout candidates: with these, Layout::needed() stays far
// below 2^64 (1e6 points, 1e8 analog samples, 2^31 frames: < 1e18 bytes).
constexpr int64_t kMaxPoints = 1000000;
constexpr int64_t kMaxAnalog = 100000000;
constexpr int64_t kMaxFrames = 2000000000;

}  // namespace

float DecodeFloat(const unsigned char* p, Processor processor) {
  uint32_t bits = 0;
  switch (processor) {
    case Processor::kIntel:
      bits = static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
             (static_cast<uint32_t>(p[2]) << 16) |
             (static_cast<uint32_t>(p[3]) << 24);
      break;
    case Processor::kMips:
      bits = (static_cast<uint32_t>(p[0]) << 24) |
             (static_cast<uint32_t>(p[1]) << 16) |
             (static_cast<uint32_t>(p[2]) << 8) | static_cast<uint32_t>(p[3]);
      break;
    case Processor::kDec: {
      // VAX F_floating: two little-endian 16-bit words, the first holding
      // sign, exponent (bias 128) and the high mantissa bits with the same
      // layout as IEEE single; the mantissa is 0.1f rather than 1.f, so the
      // IEEE reading of the swapped words is 4x the value.
      bits = (static_cast<uint32_t>(p[1]) << 24) |
             (static_cast<uint32_t>(p[0]) << 16) |
             (static_cast<uint32_t>(p[3]) << 8) | static_cast<uint32_t>(p[2]);
      if (((bits >> 23) & 0xff) == 0) {
        // Zero, or (sign set) a VAX reserved operand.
        return (bits & 0x80000000u) != 0
                   ? std::numeric_limits<float>::quiet_NaN()
                   : 0.0f;
      }
      float f;
      std::memcpy(&f, &bits, sizeof(f));
      return f / 4.0f;
    }
  }
  float f;
  std::memcpy(&f, &bits, sizeof(f));
  return f;
}

const Parameter* C3dData::Find(std::string_view group,
                               std::string_view name) const {
  for (const Parameter& p : parameters) {
    if (p.group == group && p.name == name) return &p;
  }
  return nullptr;
}

Status ParseC3d(std::string_view bytes, std::string_view source_name,
                C3dData* c3d) {
  const ErrorMaker error(source_name);
  if (bytes.size() < kBlock) {
    return error("not a C3D file: " + std::to_string(bytes.size()) +
                 " bytes, shorter than the 512-byte header");
  }
  if (static_cast<unsigned char>(bytes[1]) != kKey) {
    return error(1, "not a C3D file: header key is " +
                        Hex2(static_cast<unsigned char>(bytes[1])) +
                        ", expected 0x50");
  }
  C3dData out;
  Header& h = out.header;
  h.parameter_block = static_cast<unsigned char>(bytes[0]);
  if (h.parameter_block < 1) {
    return error(0, "parameter section pointer is 0 (expected a block >= 2)");
  }
  const size_t section = (static_cast<size_t>(h.parameter_block) - 1) * kBlock;
  if (section + 4 > bytes.size()) {
    return error(0, "parameter section pointer " +
                        std::to_string(h.parameter_block) +
                        " lies past the end of the file (" +
                        std::to_string(bytes.size()) + " bytes)");
  }
  const unsigned proc = static_cast<unsigned char>(bytes[section + 3]);
  if (!IsKnownProcessor(proc)) {
    return error(section + 3, "unknown processor type " + Hex2(proc) + " (" +
                                  std::to_string(proc) +
                                  "; expected 84 Intel, 85 DEC or 86 SGI)");
  }
  out.processor = static_cast<Processor>(proc);
  const Processor pr = out.processor;
  const unsigned char* hb = U8(bytes, 0);
  h.points = DecodeUint16(hb + 2, pr);
  h.analog_per_frame = DecodeUint16(hb + 4, pr);
  h.first_frame = DecodeUint16(hb + 6, pr);
  h.last_frame = DecodeUint16(hb + 8, pr);
  h.scale = DecodeFloat(hb + 12, pr);
  h.data_start = DecodeUint16(hb + 16, pr);
  h.analog_samples_per_frame = DecodeUint16(hb + 18, pr);
  h.rate = DecodeFloat(hb + 20, pr);

  // A section of only its 4-byte preamble (PhaseSpace) has no parameters.
  if (h.parameter_block >= 2) ParseParameters(bytes, section, &out);

  // --- storage and scale ---
  double param_scale = 0.0;
  const bool have_param_scale =
      FloatParam(out, "POINT", "SCALE", &param_scale) && param_scale != 0.0;
  const double scale = have_param_scale ? param_scale : h.scale;
  std::vector<bool> storages;
  storages.push_back(std::isfinite(scale) && scale < 0.0);
  if (std::isfinite(h.scale) && (h.scale < 0.0) != storages[0]) {
    storages.push_back(h.scale < 0.0);
  }
  double int_scale = std::fabs(scale);
  if (!(int_scale > 0.0) || !std::isfinite(int_scale)) {
    int_scale =
        std::isfinite(h.scale) && h.scale != 0.0 ? std::fabs(h.scale) : 1.0;
  }

  // --- counts ---
  std::vector<int64_t> point_counts;
  if (h.points > 0) point_counts.push_back(h.points);
  int64_t used = 0;
  if (CountParam(out, "POINT", "USED", &used) && used > 0) {
    AddUnique(&point_counts, used, kMaxPoints);
  }
  if (point_counts.empty()) {
    return error(
        "no 3D points (the header and POINT:USED say 0); "
        "analog-only or rotation-only C3D files are not motions");
  }
  double rate = 0.0;
  if (!FloatParam(out, "POINT", "RATE", &rate) || !(rate > 0.0)) {
    rate = h.rate;
  }
  if (!(rate > 0.0) || !std::isfinite(rate)) {
    return error(20,
                 "no frame rate (POINT:RATE missing and the header rate "
                 "is not positive)");
  }
  std::vector<int64_t> analog_counts = {h.analog_per_frame};
  int64_t analog_used = 0;
  double analog_rate = 0.0;
  if (CountParam(out, "ANALOG", "USED", &analog_used) && analog_used > 0) {
    if (FloatParam(out, "ANALOG", "RATE", &analog_rate) && analog_rate > 0.0) {
      const double ratio = analog_rate / rate;
      if (std::fabs(ratio - std::round(ratio)) < 1e-3 && ratio < 1e6) {
        AddUnique(&analog_counts,
                  analog_used * static_cast<int64_t>(std::llround(ratio)),
                  kMaxAnalog);
      }
    }
    if (h.analog_samples_per_frame > 0) {
      AddUnique(&analog_counts, analog_used * h.analog_samples_per_frame,
                kMaxAnalog);
    }
  }
  std::vector<int64_t> frame_counts;
  const int64_t header_frames =
      h.last_frame >= h.first_frame ? h.last_frame - h.first_frame + 1 : 0;
  int64_t param_frames = 0;
  if (CountParam(out, "POINT", "FRAMES", &param_frames) &&
      param_frames > header_frames && param_frames <= kMaxFrames) {
    frame_counts.push_back(param_frames);
  }
  if (header_frames > 0) frame_counts.push_back(header_frames);
  if (frame_counts.empty()) {
    return error(6, "no frames (header first frame " +
                        std::to_string(h.first_frame) + ", last frame " +
                        std::to_string(h.last_frame) + ")");
  }
  std::vector<int64_t> starts;
  const int64_t min_start = h.parameter_block + 1;
  if (h.data_start >= min_start) starts.push_back(h.data_start);
  int64_t param_start = 0;
  if (CountParam(out, "POINT", "DATA_START", &param_start) &&
      param_start >= min_start) {
    AddUnique(&starts, param_start, 65535);
  }
  if (starts.empty()) {
    return error(16, "no data start (header word 9 is " +
                         std::to_string(h.data_start) +
                         " and POINT:DATA_START is missing or invalid)");
  }

  // --- choose the layout the file size agrees with ---
  const uint64_t size = bytes.size();
  const Layout* exact = nullptr;
  const Layout* fits = nullptr;
  std::vector<Layout> layouts;
  for (int64_t s : starts) {
    for (int64_t f : frame_counts) {
      for (int64_t n : point_counts) {
        for (bool fl : storages) {
          for (int64_t a : analog_counts) {
            layouts.push_back(
                Layout{(static_cast<size_t>(s) - 1) * kBlock, f, n, fl, a});
          }
        }
      }
    }
  }
  for (const Layout& l : layouts) {
    if (l.needed() > size) continue;
    if (fits == nullptr) fits = &l;
    if (size - l.needed() < kBlock) {
      exact = &l;
      break;
    }
  }
  const Layout* chosen = exact != nullptr ? exact : fits;
  if (chosen == nullptr) {
    const Layout& first = layouts[0];  // the preferred reading
    const uint64_t complete =
        size > first.data_offset
            ? (size - first.data_offset) / first.frame_bytes()
            : 0;
    return error(first.data_offset,
                 "file is truncated: " + std::to_string(first.frames) +
                     " frames of " + std::to_string(first.frame_bytes()) +
                     " bytes (" + std::to_string(first.points) + " points, " +
                     std::to_string(first.analog) + " analog samples, " +
                     (first.float_storage ? "float" : "int16") +
                     ") from here need " + std::to_string(first.needed()) +
                     " bytes, the file has " + std::to_string(size) +
                     " (only " + std::to_string(complete) +
                     " complete frames)" +
                     (layouts.size() > 1 ? "; other header/parameter "
                                           "readings do not fit either"
                                         : ""));
  }
  out.points = static_cast<int>(chosen->points);
  out.frames = static_cast<int>(chosen->frames);
  out.analog_per_frame = static_cast<int>(chosen->analog);
  out.float_storage = chosen->float_storage;
  out.scale = int_scale;
  out.data_offset = chosen->data_offset;
  out.rate = rate;

  // --- labels ---
  std::vector<std::string> labels;
  if (const Parameter* p = out.Find("POINT", "LABELS")) labels = Strings(*p);
  for (int k = 2; k < 100; ++k) {
    const Parameter* p = out.Find("POINT", "LABELS" + std::to_string(k));
    if (p == nullptr) break;
    const std::vector<std::string> more = Strings(*p);
    labels.insert(labels.end(), more.begin(), more.end());
  }
  labels.resize(static_cast<size_t>(out.points));
  const std::vector<std::string> raw_labels = labels;
  std::map<std::string, int> seen;
  for (int i = 0; i < out.points; ++i) {
    std::string& l = labels[static_cast<size_t>(i)];
    if (l.empty()) l = "point" + std::to_string(i + 1);
    const int n = ++seen[l];
    if (n > 1) l += "_" + std::to_string(n);  // duplicate labels (SIMI, BTS)
  }
  out.labels = std::move(labels);
  if (const Parameter* p = out.Find("POINT", "UNITS")) {
    const std::vector<std::string> u = Strings(*p);
    // Optotrak stores one unit per point: the first non-empty one is used.
    for (const std::string& s : u) {
      if (!s.empty()) {
        out.units = s;
        break;
      }
    }
  }

  // --- decode ---
  const int np = out.points;
  const size_t frame_bytes = static_cast<size_t>(chosen->frame_bytes());
  // A residual word < 0 marks an invalid sample. Float files store the
  // 16-bit word as a float, some as its unsigned value (65535 for -1), so
  // bit 15 of the word is what counts.
  auto invalid_residual = [&](double r) {
    if (!(r >= 0.0)) return true;  // negative or NaN
    if (!out.float_storage || r >= 65536.0) return false;
    return (static_cast<uint32_t>(r) & 0x8000u) != 0;
  };
  // |coordinate| >= 1e8 units is a gap sentinel (SIMI writes -1e9), never
  // a position.
  constexpr double kSentinel = 1e8;
  auto decode = [&](bool honor_residuals) {
    out.positions.resize(out.frames, 3 * np);
    int64_t valid = 0;
    for (int f = 0; f < out.frames; ++f) {
      const unsigned char* base =
          U8(bytes, out.data_offset + static_cast<size_t>(f) * frame_bytes);
      for (int p = 0; p < np; ++p) {
        double x, y, z, r;
        if (out.float_storage) {
          const unsigned char* q = base + 16 * static_cast<size_t>(p);
          x = DecodeFloat(q, pr);
          y = DecodeFloat(q + 4, pr);
          z = DecodeFloat(q + 8, pr);
          r = DecodeFloat(q + 12, pr);
        } else {
          const unsigned char* q = base + 8 * static_cast<size_t>(p);
          x = DecodeInt16(q, pr) * out.scale;
          y = DecodeInt16(q + 2, pr) * out.scale;
          z = DecodeInt16(q + 4, pr) * out.scale;
          r = DecodeInt16(q + 6, pr);
        }
        bool ok = std::fabs(x) < kSentinel && std::fabs(y) < kSentinel &&
                  std::fabs(z) < kSentinel;  // also false for NaN
        if (honor_residuals) {
          ok = ok && !invalid_residual(r);
        } else {
          ok = ok && !(x == 0.0 && y == 0.0 && z == 0.0);
        }
        const double nan = std::numeric_limits<double>::quiet_NaN();
        out.positions(f, 3 * p + 0) = ok ? x : nan;
        out.positions(f, 3 * p + 1) = ok ? y : nan;
        out.positions(f, 3 * p + 2) = ok ? z : nan;
        if (ok) ++valid;
      }
    }
    return valid;
  };
  if (decode(true) == 0) {
    // Every sample flagged invalid: if non-zero coordinates are there
    // anyway, the writer misused the residual word (SIMI); keep them, with
    // exact (0,0,0) as the gap marker.
    if (decode(false) > 0) {
      out.residuals_ignored = true;
    } else {
      return error(
          "no valid 3D samples: every point of every frame is "
          "flagged invalid (residual < 0) or all zero");
    }
  }

  // --- model outputs ---
  // Vicon files also store PlugInGait angles, forces, moments and powers as
  // "points" (listed in POINT:ANGLES, ... and POINT:TYPE_GROUPS): they are
  // not positions and are dropped.
  {
    std::vector<std::string> kinds = {"ANGLES", "FORCES",  "MOMENTS",
                                      "POWERS", "SCALARS", "REACTIONS"};
    if (const Parameter* tg = out.Find("POINT", "TYPE_GROUPS")) {
      const std::vector<std::string> t = Strings(*tg);
      for (size_t i = 0; i < t.size(); i += 2) kinds.push_back(Upper(t[i]));
    }
    std::vector<std::string> outputs;
    for (const std::string& k : kinds) {
      if (k == "LABELS" || k.rfind("LABELS", 0) == 0) continue;
      if (const Parameter* p = out.Find("POINT", k)) {
        const std::vector<std::string> names = Strings(*p);
        outputs.insert(outputs.end(), names.begin(), names.end());
      }
    }
    if (!outputs.empty()) {
      std::sort(outputs.begin(), outputs.end());
      std::vector<int> keep;
      for (int p = 0; p < np; ++p) {
        if (!std::binary_search(outputs.begin(), outputs.end(),
                                raw_labels[static_cast<size_t>(p)])) {
          keep.push_back(p);
        }
      }
      if (keep.empty()) {
        return error("no marker points: all " + std::to_string(np) +
                     " points are model outputs (POINT:ANGLES, FORCES, ...)");
      }
      if (static_cast<int>(keep.size()) < np) {
        out.model_outputs_dropped = np - static_cast<int>(keep.size());
        Eigen::MatrixXd kept(out.frames,
                             3 * static_cast<Eigen::Index>(keep.size()));
        std::vector<std::string> kept_labels;
        for (size_t i = 0; i < keep.size(); ++i) {
          kept.middleCols(3 * static_cast<Eigen::Index>(i), 3) =
              out.positions.middleCols(3 * keep[i], 3);
          kept_labels.push_back(out.labels[static_cast<size_t>(keep[i])]);
        }
        out.positions = std::move(kept);
        out.labels = std::move(kept_labels);
        if (!out.positions.array().isFinite().any()) {
          return error("no valid 3D samples among the marker points");
        }
      }
    }
  }

  // --- units ---
  out.unit_scale_mm = reader_util::LengthUnitToMm(out.units);
  if (out.unit_scale_mm == 0.0) {
    // Missing or unknown: metres when the whole capture fits in a 20-unit
    // box (a person in metres), else millimetres (the C3D default).
    out.unit_scale_mm = reader_util::InferMarkerUnitMm(
        out.positions.data(), static_cast<size_t>(out.positions.size()));
  }
  *c3d = std::move(out);
  return Status::OK();
}

Status ReadC3d(std::string_view bytes, std::string_view source_name,
               const ReadOptions& options, Motion* motion) {
  if (!std::isfinite(options.unit_scale_mm)) {
    return Status::InvalidArgument(std::string(source_name) +
                                   ": unit_scale_mm must be finite");
  }
  C3dData c3d;
  MOTIONDB_RETURN_IF_ERROR(ParseC3d(bytes, source_name, &c3d));
  const double scale =
      options.unit_scale_mm > 0.0 ? options.unit_scale_mm : c3d.unit_scale_mm;
  motion->source_format = "c3d";
  motion->fps = c3d.rate;
  motion->point_names = std::move(c3d.labels);
  motion->positions = std::move(c3d.positions);
  // Float coordinates times any finite scale stay finite in double.
  if (scale != 1.0) motion->positions *= scale;
  AssignBodyParts(motion);
  return Status::OK();
}

}  // namespace c3d
}  // namespace motiondb
