// WritePositionsC3d (declared in core/io/motion_io.h): a minimal, widely
// readable C3D file: Intel byte order, float point data (POINT:SCALE < 0),
// no analog channels, millimetres.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "core/io/motion_io.h"

namespace motiondb {
namespace {

constexpr int kBlock = 512;
constexpr int kParameterBlock = 2;  // 1-based block of the parameter section
constexpr int kIntelProcessor = 84;
constexpr size_t kMaxLabelsPerParameter = 255;  // dims are single bytes
constexpr size_t kMaxLabelLength = 255;

void PutU8(std::string* out, int v) { out->push_back(static_cast<char>(v)); }
void PutI16(std::string* out, int v) {
  const uint16_t u = static_cast<uint16_t>(v);
  out->push_back(static_cast<char>(u & 0xff));
  out->push_back(static_cast<char>(u >> 8));
}
void PutF32(std::string* out, float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<char>(u >> (8 * i)));
}

// Builds the parameter section entries (groups and parameters).
class ParameterWriter {
 public:
  void Group(int id, const std::string& name) {
    std::string e;
    PutU8(&e, static_cast<int>(name.size()));
    PutU8(&e, -id);
    e += name;
    last_offset_at_ = body_.size() + e.size();
    PutI16(&e, 3);  // offset to the next entry: itself + an empty description
    PutU8(&e, 0);
    body_ += e;
  }
  // `type`: -1 char, 2 int16, 4 float. `data` holds the encoded values.
  void Param(int group, const std::string& name, int type,
             const std::vector<int>& dims, const std::string& data) {
    std::string tail;
    PutU8(&tail, type);
    PutU8(&tail, static_cast<int>(dims.size()));
    for (int d : dims) PutU8(&tail, d);
    tail += data;
    PutU8(&tail, 0);  // description length
    std::string e;
    PutU8(&e, static_cast<int>(name.size()));
    PutU8(&e, group);
    e += name;
    last_offset_at_ = body_.size() + e.size();
    PutI16(&e, static_cast<int>(tail.size()) + 2);
    body_ += e + tail;
  }
  void Int(int group, const std::string& name, int v) {
    std::string d;
    PutI16(&d, v);
    Param(group, name, 2, {}, d);
  }
  void Float(int group, const std::string& name, float v) {
    std::string d;
    PutF32(&d, v);
    Param(group, name, 4, {}, d);
  }
  void Strings(int group, const std::string& name,
               const std::vector<std::string>& values, size_t width) {
    std::string d;
    for (const std::string& v : values) {
      std::string s = v.substr(0, width);
      s.resize(width, ' ');
      d += s;
    }
    Param(group, name, -1,
          {static_cast<int>(width), static_cast<int>(values.size())}, d);
  }
  // The section: entries, the last one's offset 0 (the C3D end marker).
  std::string Finish() const {
    std::string out = body_;
    out[last_offset_at_] = out[last_offset_at_ + 1] = '\0';
    return out;
  }

 private:
  std::string body_;
  size_t last_offset_at_ = 0;
};

Status CheckC3dArgs(const std::string& path,
                    const std::vector<std::string>& point_names, double fps,
                    const Eigen::MatrixXd& positions) {
  const size_t points = point_names.size();
  if (positions.cols() != static_cast<Eigen::Index>(3 * points)) {
    return Status::InvalidArgument(path + ": positions have " +
                                   std::to_string(positions.cols()) +
                                   " columns for " + std::to_string(points) +
                                   " points");
  }
  if (points == 0 || points > 32767) {
    return Status::InvalidArgument(path + ": C3D holds 1..32767 points, got " +
                                   std::to_string(points));
  }
  if (!(fps > 0) || !std::isfinite(fps)) {
    return Status::InvalidArgument(path + ": fps must be positive");
  }
  const int64_t frames = positions.rows();
  if (frames < 1 || frames > 10000000) {
    return Status::InvalidArgument(path + ": C3D needs 1..10000000 frames, got " +
                                   std::to_string(frames));
  }
  return Status::OK();
}

// `residuals`, when given, has a valid residual for every finite sample.
Status CheckResiduals(const std::string& path, const Eigen::MatrixXd& positions,
                      const Eigen::MatrixXf* residuals) {
  if (residuals == nullptr) return Status::OK();
  if (residuals->rows() != positions.rows() ||
      3 * residuals->cols() != positions.cols()) {
    return Status::InvalidArgument(path + ": residuals are not frames x points");
  }
  for (Eigen::Index f = 0; f < residuals->rows(); ++f) {
    for (Eigen::Index p = 0; p < residuals->cols(); ++p) {
      const float r = (*residuals)(f, p);
      if (positions.block<1, 3>(f, 3 * p).allFinite() &&
          !(r >= 0.0f && r < 32768.0f)) {
        return Status::InvalidArgument(
            path + ": frame " + std::to_string(f) + ", point " +
            std::to_string(p) + ": residual " + std::to_string(r) +
            " is not a valid residual (0 <= r < 32768)");
      }
    }
  }
  return Status::OK();
}

// The parameter section (whole blocks); *data_start is the block where
// the point data begins.
std::string ParameterSection(const std::vector<std::string>& point_names,
                             double fps, int64_t frames, int* data_start) {
  const size_t points = point_names.size();
  size_t width = 1;
  for (const std::string& n : point_names)
    width = std::max(width, std::min(n.size(), kMaxLabelLength));
  // The section size decides DATA_START, which is itself a parameter: write
  // it with a placeholder, then patch (the entry's size does not change).
  *data_start = 0;
  std::string section;
  for (int pass = 0; pass < 2; ++pass) {
    ParameterWriter pw;
    pw.Group(1, "POINT");
    pw.Int(1, "USED", static_cast<int>(points));
    pw.Float(1, "SCALE", -1.0f);
    pw.Float(1, "RATE", static_cast<float>(fps));
    pw.Int(1, "DATA_START", *data_start);
    // Header frame words are 16-bit; longer motions state FRAMES as float.
    if (frames <= 32767) {
      pw.Int(1, "FRAMES", static_cast<int>(frames));
    } else {
      pw.Float(1, "FRAMES", static_cast<float>(frames));
    }
    pw.Strings(1, "UNITS", {"mm"}, 2);
    for (size_t first = 0, chunk = 1; first < points;
         first += kMaxLabelsPerParameter, ++chunk) {
      const size_t end = std::min(points, first + kMaxLabelsPerParameter);
      const std::vector<std::string> labels(point_names.begin() + first,
                                            point_names.begin() + end);
      pw.Strings(1, chunk == 1 ? "LABELS" : "LABELS" + std::to_string(chunk),
                 labels, width);
    }
    pw.Group(2, "ANALOG");
    pw.Int(2, "USED", 0);
    pw.Float(2, "RATE", 0.0f);
    section.clear();
    PutU8(&section, 1);
    PutU8(&section, 0x50);
    const std::string entries = pw.Finish();
    const size_t used = 4 + entries.size();
    const int blocks = static_cast<int>((used + kBlock - 1) / kBlock);
    PutU8(&section, blocks);
    PutU8(&section, kIntelProcessor);
    section += entries;
    section.resize(static_cast<size_t>(blocks) * kBlock, '\0');
    *data_start = kParameterBlock + blocks;
  }
  return section;
}

std::string HeaderBlock(size_t points, int64_t frames, double fps,
                        int data_start) {
  std::string header;
  PutU8(&header, kParameterBlock);
  PutU8(&header, 0x50);
  PutI16(&header, static_cast<int>(points));
  PutI16(&header, 0);  // analog measurements per frame
  PutI16(&header, 1);  // first frame
  PutI16(&header, static_cast<int>(std::min<int64_t>(frames, 65535)));
  PutI16(&header, 0);  // max interpolation gap
  PutF32(&header, -1.0f);
  PutI16(&header, data_start);
  PutI16(&header, 0);  // analog samples per frame
  PutF32(&header, static_cast<float>(fps));
  header.resize(kBlock, '\0');
  return header;
}

// Float points, residual 0 or from `residuals` (valid) or -1 (missing),
// padded to a block.
void WritePointData(const Eigen::MatrixXd& positions, size_t points,
                    const Eigen::MatrixXf* residuals, std::ofstream* out) {
  const int64_t frames = positions.rows();
  std::string frame;
  for (int64_t f = 0; f < frames; ++f) {
    frame.clear();
    for (size_t k = 0; k < points; ++k) {
      const double x = positions(f, 3 * k), y = positions(f, 3 * k + 1),
                   z = positions(f, 3 * k + 2);
      if (std::isfinite(x) && std::isfinite(y) && std::isfinite(z)) {
        PutF32(&frame, static_cast<float>(x));
        PutF32(&frame, static_cast<float>(y));
        PutF32(&frame, static_cast<float>(z));
        // Residual >= 0: a valid sample.
        PutF32(&frame, residuals != nullptr
                           ? (*residuals)(f, static_cast<Eigen::Index>(k))
                           : 0.0f);
      } else {
        for (int i = 0; i < 3; ++i) PutF32(&frame, 0.0f);
        PutF32(&frame, -1.0f);  // negative residual: invalid sample
      }
    }
    out->write(frame.data(), static_cast<std::streamsize>(frame.size()));
  }
  // Readers expect whole 512-byte blocks.
  const uint64_t data_bytes = static_cast<uint64_t>(frames) * points * 16;
  const std::string pad((kBlock - data_bytes % kBlock) % kBlock, '\0');
  out->write(pad.data(), static_cast<std::streamsize>(pad.size()));
}

}  // namespace

Status WritePositionsC3d(const std::string& path,
                         const std::vector<std::string>& point_names,
                         double fps, const Eigen::MatrixXd& positions,
                         const Eigen::MatrixXf* residuals) {
  MOTIONDB_RETURN_IF_ERROR(CheckC3dArgs(path, point_names, fps, positions));
  MOTIONDB_RETURN_IF_ERROR(CheckResiduals(path, positions, residuals));
  const size_t points = point_names.size();
  const int64_t frames = positions.rows();
  int data_start = 0;
  const std::string section =
      ParameterSection(point_names, fps, frames, &data_start);
  const std::string header = HeaderBlock(points, frames, fps, data_start);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Status::IOError(path + ": cannot open for writing");
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  out.write(section.data(), static_cast<std::streamsize>(section.size()));
  WritePointData(positions, points, residuals, &out);
  out.flush();
  if (!out) return Status::IOError(path + ": write failed");
  return Status::OK();
}

}  // namespace motiondb
