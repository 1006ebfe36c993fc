// The C3D reader: header, the choice of data layout, labels, point
// decoding and the dropping of model outputs (parameters: c3d_parameters.cc).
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

#include "core/io/c3d_internal.h"
#include "core/io/reader_util.h"

namespace motiondb {
namespace c3d {

namespace {

using internal::CountParam;
using internal::DecodeInt16;
using internal::DecodeUint16;
using internal::FloatParam;
using internal::Strings;
using internal::U8;
using internal::Upper;

constexpr size_t kBlock = 512;
constexpr unsigned char kKey = 0x50;

std::string Hex2(unsigned v) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out = "0x";
  out.push_back(kHex[(v >> 4) & 0xf]);
  out.push_back(kHex[v & 0xf]);
  return out;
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

// Header block checks and fields; *section is the byte offset of the
// parameter section.
Status ParseHeader(std::string_view bytes, const ErrorMaker& error,
                   C3dData* out, size_t* section) {
  if (bytes.size() < kBlock) {
    return error("not a C3D file: " + std::to_string(bytes.size()) +
                 " bytes, shorter than the 512-byte header");
  }
  if (static_cast<unsigned char>(bytes[1]) != kKey) {
    return error(1, "not a C3D file: header key is " +
                        Hex2(static_cast<unsigned char>(bytes[1])) +
                        ", expected 0x50");
  }
  Header& h = out->header;
  h.parameter_block = static_cast<unsigned char>(bytes[0]);
  if (h.parameter_block < 1) {
    return error(0, "parameter section pointer is 0 (expected a block >= 2)");
  }
  *section = (static_cast<size_t>(h.parameter_block) - 1) * kBlock;
  if (*section + 4 > bytes.size()) {
    return error(0, "parameter section pointer " +
                        std::to_string(h.parameter_block) +
                        " lies past the end of the file (" +
                        std::to_string(bytes.size()) + " bytes)");
  }
  const unsigned proc = static_cast<unsigned char>(bytes[*section + 3]);
  if (!IsKnownProcessor(proc)) {
    return error(*section + 3, "unknown processor type " + Hex2(proc) + " (" +
                                   std::to_string(proc) +
                                   "; expected 84 Intel, 85 DEC or 86 SGI)");
  }
  out->processor = static_cast<Processor>(proc);
  const Processor pr = out->processor;
  const unsigned char* hb = U8(bytes, 0);
  h.points = DecodeUint16(hb + 2, pr);
  h.analog_per_frame = DecodeUint16(hb + 4, pr);
  h.first_frame = DecodeUint16(hb + 6, pr);
  h.last_frame = DecodeUint16(hb + 8, pr);
  h.scale = DecodeFloat(hb + 12, pr);
  h.data_start = DecodeUint16(hb + 16, pr);
  h.analog_samples_per_frame = DecodeUint16(hb + 18, pr);
  h.rate = DecodeFloat(hb + 20, pr);
  return Status::OK();
}

// Every reading of the layout the header and parameters allow, most
// trusted first; the file size picks one (ChooseLayout).
struct Candidates {
  std::vector<bool> storages;  // float storage?
  double int_scale = 1.0;
  std::vector<int64_t> point_counts;
  double rate = 0.0;
  std::vector<int64_t> analog_counts;
  std::vector<int64_t> frame_counts;
  std::vector<int64_t> starts;
};

// Storage (the sign of the scale), the int16 scale and the point counts.
Status StorageAndPoints(const C3dData& out, const ErrorMaker& error,
                        Candidates* c) {
  const Header& h = out.header;
  double param_scale = 0.0;
  const bool have_param_scale =
      FloatParam(out, "POINT", "SCALE", &param_scale) && param_scale != 0.0;
  const double scale = have_param_scale ? param_scale : h.scale;
  c->storages.push_back(std::isfinite(scale) && scale < 0.0);
  if (std::isfinite(h.scale) && (h.scale < 0.0) != c->storages[0]) {
    c->storages.push_back(h.scale < 0.0);
  }
  c->int_scale = std::fabs(scale);
  if (!(c->int_scale > 0.0) || !std::isfinite(c->int_scale)) {
    c->int_scale =
        std::isfinite(h.scale) && h.scale != 0.0 ? std::fabs(h.scale) : 1.0;
  }
  if (h.points > 0) c->point_counts.push_back(h.points);
  int64_t used = 0;
  if (CountParam(out, "POINT", "USED", &used) && used > 0) {
    AddUnique(&c->point_counts, used, kMaxPoints);
  }
  if (c->point_counts.empty()) {
    return error(
        "no 3D points (the header and POINT:USED say 0); "
        "analog-only or rotation-only C3D files are not motions");
  }
  return Status::OK();
}

// The frame rate and the analog samples stored per 3D frame.
Status RateAndAnalog(const C3dData& out, const ErrorMaker& error,
                     Candidates* c) {
  const Header& h = out.header;
  double rate = 0.0;
  if (!FloatParam(out, "POINT", "RATE", &rate) || !(rate > 0.0)) {
    rate = h.rate;
  }
  if (!(rate > 0.0) || !std::isfinite(rate)) {
    return error(20,
                 "no frame rate (POINT:RATE missing and the header rate "
                 "is not positive)");
  }
  c->rate = rate;
  c->analog_counts = {h.analog_per_frame};
  int64_t analog_used = 0;
  double analog_rate = 0.0;
  if (CountParam(out, "ANALOG", "USED", &analog_used) && analog_used > 0) {
    if (FloatParam(out, "ANALOG", "RATE", &analog_rate) && analog_rate > 0.0) {
      const double ratio = analog_rate / rate;
      if (std::fabs(ratio - std::round(ratio)) < 1e-3 && ratio < 1e6) {
        AddUnique(&c->analog_counts,
                  analog_used * static_cast<int64_t>(std::llround(ratio)),
                  kMaxAnalog);
      }
    }
    if (h.analog_samples_per_frame > 0) {
      AddUnique(&c->analog_counts, analog_used * h.analog_samples_per_frame,
                kMaxAnalog);
    }
  }
  return Status::OK();
}

// Frame counts and data start blocks.
Status FramesAndStarts(const C3dData& out, const ErrorMaker& error,
                       Candidates* c) {
  const Header& h = out.header;
  const int64_t header_frames =
      h.last_frame >= h.first_frame ? h.last_frame - h.first_frame + 1 : 0;
  int64_t param_frames = 0;
  if (CountParam(out, "POINT", "FRAMES", &param_frames) &&
      param_frames > header_frames && param_frames <= kMaxFrames) {
    c->frame_counts.push_back(param_frames);
  }
  if (header_frames > 0) c->frame_counts.push_back(header_frames);
  if (c->frame_counts.empty()) {
    return error(6, "no frames (header first frame " +
                        std::to_string(h.first_frame) + ", last frame " +
                        std::to_string(h.last_frame) + ")");
  }
  const int64_t min_start = h.parameter_block + 1;
  if (h.data_start >= min_start) c->starts.push_back(h.data_start);
  int64_t param_start = 0;
  if (CountParam(out, "POINT", "DATA_START", &param_start) &&
      param_start >= min_start) {
    AddUnique(&c->starts, param_start, 65535);
  }
  if (c->starts.empty()) {
    return error(16, "no data start (header word 9 is " +
                         std::to_string(h.data_start) +
                         " and POINT:DATA_START is missing or invalid)");
  }
  return Status::OK();
}

Status TruncatedError(const std::vector<Layout>& layouts, uint64_t size,
                      const ErrorMaker& error) {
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

// The layout the file size agrees with: the first that ends within the
// last block, else the first that fits. Sets the layout fields of *out.
Status ChooseLayout(uint64_t size, const Candidates& c,
                    const ErrorMaker& error, C3dData* out) {
  const Layout* exact = nullptr;
  const Layout* fits = nullptr;
  std::vector<Layout> layouts;
  for (int64_t s : c.starts) {
    for (int64_t f : c.frame_counts) {
      for (int64_t n : c.point_counts) {
        for (bool fl : c.storages) {
          for (int64_t a : c.analog_counts) {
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
  Layout truncated{};
  if (chosen == nullptr) {
    // Too short for every reading: keep the complete frames of the
    // preferred one, or fail when not even one frame is there.
    truncated = layouts[0];
    const uint64_t complete =
        size > truncated.data_offset
            ? (size - truncated.data_offset) / truncated.frame_bytes()
            : 0;
    if (complete == 0) return TruncatedError(layouts, size, error);
    out->truncation_warning =
        "file is truncated: " + std::to_string(truncated.frames) +
        " frames stated, " + std::to_string(complete) +
        " complete frames in its " + std::to_string(size) +
        " bytes; read those";
    truncated.frames = static_cast<int64_t>(complete);
    chosen = &truncated;
  }
  out->points = static_cast<int>(chosen->points);
  out->frames = static_cast<int>(chosen->frames);
  out->analog_per_frame = static_cast<int>(chosen->analog);
  out->float_storage = chosen->float_storage;
  out->scale = c.int_scale;
  out->data_offset = chosen->data_offset;
  out->rate = c.rate;
  return Status::OK();
}

// POINT:LABELS (and LABELS2, ...), made unique and non-empty, and
// POINT:UNITS. *raw_labels: the labels as stored, one per point.
void ReadLabels(C3dData* out, std::vector<std::string>* raw_labels) {
  std::vector<std::string> labels;
  if (const Parameter* p = out->Find("POINT", "LABELS")) labels = Strings(*p);
  for (int k = 2; k < 100; ++k) {
    const Parameter* p = out->Find("POINT", "LABELS" + std::to_string(k));
    if (p == nullptr) break;
    const std::vector<std::string> more = Strings(*p);
    labels.insert(labels.end(), more.begin(), more.end());
  }
  labels.resize(static_cast<size_t>(out->points));
  *raw_labels = labels;
  std::map<std::string, int> seen;
  for (int i = 0; i < out->points; ++i) {
    std::string& l = labels[static_cast<size_t>(i)];
    if (l.empty()) l = "point" + std::to_string(i + 1);
    const int n = ++seen[l];
    if (n > 1) l += "_" + std::to_string(n);  // duplicate labels (SIMI, BTS)
  }
  out->labels = std::move(labels);
  if (const Parameter* p = out->Find("POINT", "UNITS")) {
    const std::vector<std::string> u = Strings(*p);
    // Optotrak stores one unit per point: the first non-empty one is used.
    for (const std::string& s : u) {
      if (!s.empty()) {
        out->units = s;
        break;
      }
    }
  }
}

// A residual word < 0 marks an invalid sample. Float files store the
// 16-bit word as a float, some as its unsigned value (65535 for -1), so
// bit 15 of the word is what counts.
bool InvalidResidual(double r, bool float_storage) {
  if (!(r >= 0.0)) return true;  // negative or NaN
  if (!float_storage || r >= 65536.0) return false;
  return (static_cast<uint32_t>(r) & 0x8000u) != 0;
}

// Fills out->positions from the point data; returns the number of valid
// samples. Without `honor_residuals`, exact (0,0,0) marks a gap instead.
int64_t DecodePoints(std::string_view bytes, bool honor_residuals,
                     C3dData* out) {
  // |coordinate| >= 1e8 units is a gap sentinel (SIMI writes -1e9), never
  // a position.
  constexpr double kSentinel = 1e8;
  // Locals, so the stores into the matrix need not reload *out.
  const int np = out->points;
  const int frames = out->frames;
  const Processor pr = out->processor;
  const bool float_storage = out->float_storage;
  const double scale = out->scale;
  const size_t data_offset = out->data_offset;
  const size_t frame_bytes =
      static_cast<size_t>(4 * np + out->analog_per_frame) *
      (float_storage ? 4 : 2);
  out->positions.resize(frames, 3 * np);
  out->residuals.resize(frames, np);
  double* const pos = out->positions.data();  // column-major
  const size_t rows = static_cast<size_t>(frames);
  int64_t valid = 0;
  for (int f = 0; f < frames; ++f) {
    const unsigned char* base =
        U8(bytes, data_offset + static_cast<size_t>(f) * frame_bytes);
    for (int p = 0; p < np; ++p) {
      double x, y, z, r;
      if (float_storage) {
        const unsigned char* q = base + 16 * static_cast<size_t>(p);
        x = DecodeFloat(q, pr);
        y = DecodeFloat(q + 4, pr);
        z = DecodeFloat(q + 8, pr);
        r = DecodeFloat(q + 12, pr);
      } else {
        const unsigned char* q = base + 8 * static_cast<size_t>(p);
        x = DecodeInt16(q, pr) * scale;
        y = DecodeInt16(q + 2, pr) * scale;
        z = DecodeInt16(q + 4, pr) * scale;
        r = DecodeInt16(q + 6, pr);
      }
      bool ok = std::fabs(x) < kSentinel && std::fabs(y) < kSentinel &&
                std::fabs(z) < kSentinel;  // also false for NaN
      if (honor_residuals) {
        ok = ok && !InvalidResidual(r, float_storage);
      } else {
        ok = ok && !(x == 0.0 && y == 0.0 && z == 0.0);
      }
      const double nan = std::numeric_limits<double>::quiet_NaN();
      double* col = pos + static_cast<size_t>(3 * p) * rows + f;
      col[0] = ok ? x : nan;
      col[rows] = ok ? y : nan;
      col[2 * rows] = ok ? z : nan;
      out->residuals(f, p) = ok && honor_residuals
                                 ? static_cast<float>(r)
                                 : std::numeric_limits<float>::quiet_NaN();
      if (ok) ++valid;
    }
  }
  return valid;
}

// Names listed in POINT:ANGLES, FORCES, ... and POINT:TYPE_GROUPS, sorted.
std::vector<std::string> ModelOutputNames(const C3dData& out) {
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
  std::sort(outputs.begin(), outputs.end());
  return outputs;
}

// Vicon files also store PlugInGait angles, forces, moments and powers as
// "points" (listed in POINT:ANGLES, ... and POINT:TYPE_GROUPS): they are
// not positions and are dropped.
Status DropModelOutputs(const std::vector<std::string>& raw_labels,
                        const ErrorMaker& error, C3dData* out) {
  const std::vector<std::string> outputs = ModelOutputNames(*out);
  if (outputs.empty()) return Status::OK();
  const int np = out->points;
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
  if (static_cast<int>(keep.size()) == np) return Status::OK();
  out->model_outputs_dropped = np - static_cast<int>(keep.size());
  Eigen::MatrixXd kept(out->frames, 3 * static_cast<Eigen::Index>(keep.size()));
  Eigen::MatrixXf kept_residuals(out->frames,
                                 static_cast<Eigen::Index>(keep.size()));
  std::vector<std::string> kept_labels;
  for (size_t i = 0; i < keep.size(); ++i) {
    const Eigen::Index k = static_cast<Eigen::Index>(i);
    kept.middleCols(3 * k, 3) = out->positions.middleCols(3 * keep[i], 3);
    kept_residuals.col(k) = out->residuals.col(keep[i]);
    kept_labels.push_back(out->labels[static_cast<size_t>(keep[i])]);
  }
  out->positions = std::move(kept);
  out->residuals = std::move(kept_residuals);
  out->labels = std::move(kept_labels);
  if (!out->positions.array().isFinite().any()) {
    return error("no valid 3D samples among the marker points");
  }
  return Status::OK();
}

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

Status ParseC3d(std::string_view bytes, std::string_view source_name,
                C3dData* c3d) {
  const ErrorMaker error(source_name);
  C3dData out;
  size_t section = 0;
  MOTIONDB_RETURN_IF_ERROR(ParseHeader(bytes, error, &out, &section));
  // A section of only its 4-byte preamble (PhaseSpace) has no parameters.
  if (out.header.parameter_block >= 2) {
    internal::ParseParameters(bytes, section, &out);
  }
  Candidates candidates;
  MOTIONDB_RETURN_IF_ERROR(StorageAndPoints(out, error, &candidates));
  MOTIONDB_RETURN_IF_ERROR(RateAndAnalog(out, error, &candidates));
  MOTIONDB_RETURN_IF_ERROR(FramesAndStarts(out, error, &candidates));
  MOTIONDB_RETURN_IF_ERROR(ChooseLayout(bytes.size(), candidates, error, &out));
  std::vector<std::string> raw_labels;
  ReadLabels(&out, &raw_labels);
  if (DecodePoints(bytes, true, &out) == 0) {
    // Every sample flagged invalid: if non-zero coordinates are there
    // anyway, the writer misused the residual word (SIMI); keep them, with
    // exact (0,0,0) as the gap marker.
    if (DecodePoints(bytes, false, &out) > 0) {
      out.residuals_ignored = true;
    } else {
      return error(
          "no valid 3D samples: every point of every frame is "
          "flagged invalid (residual < 0) or all zero");
    }
  }
  MOTIONDB_RETURN_IF_ERROR(DropModelOutputs(raw_labels, error, &out));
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
               const ReadOptions& options, Motion* motion,
               Eigen::MatrixXf* residuals) {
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
  motion->warnings.clear();
  if (!c3d.truncation_warning.empty()) {
    motion->warnings.push_back(c3d.truncation_warning);
  }
  if (residuals != nullptr) *residuals = std::move(c3d.residuals);
  // Float coordinates times any finite scale stay finite in double.
  if (scale != 1.0) motion->positions *= scale;
  AssignBodyParts(motion);
  return Status::OK();
}

}  // namespace c3d
}  // namespace motiondb
