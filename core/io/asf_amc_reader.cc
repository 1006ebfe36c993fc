#include "core/io/asf_amc_reader.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/io/reader_util.h"

namespace motiondb {
namespace asf {

namespace {

using reader_util::ParseFiniteDouble;
using reader_util::ParseInt64;
using reader_util::Quote;
using reader_util::SplitWhitespace;

using reader_util::kDegToRad;
constexpr double kCmuRate = 120.0;  // CMU AMC files: 120 Hz, not stated
// Upper bound on AMC frames kept in memory (about 30 minutes at 120 Hz
// times ten): protects the server from a tiny file of frame numbers.
constexpr int64_t kMaxFrames = 2000000;

bool IsRotation(Dof d) {
  return d == Dof::kRx || d == Dof::kRy || d == Dof::kRz;
}
bool IsTranslation(Dof d) {
  return d == Dof::kTx || d == Dof::kTy || d == Dof::kTz;
}
int AxisOf(Dof d) {
  switch (d) {
    case Dof::kRx:
    case Dof::kTx:
      return 0;
    case Dof::kRy:
    case Dof::kTy:
      return 1;
    case Dof::kRz:
    case Dof::kTz:
      return 2;
    case Dof::kL:
      return -1;
  }
  return -1;
}

Eigen::Matrix3d AxisRotation(int axis, double radians) {
  const double c = std::cos(radians);
  const double s = std::sin(radians);
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  const int a = (axis + 1) % 3;
  const int b = (axis + 2) % 3;
  r(a, a) = c;
  r(a, b) = -s;
  r(b, a) = s;
  r(b, b) = c;
  return r;
}

// Euler angles `angles` (radians, indexed x,y,z) applied in `order`, the
// first letter first: R = R_last * R_mid * R_first.
Eigen::Matrix3d EulerRotation(const Eigen::Vector3d& angles,
                              const std::string& order) {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  for (char c : order) {
    const int axis = c - 'X';
    r = AxisRotation(axis, angles[axis]) * r;
  }
  return r;
}

}  // namespace

namespace {

// Reads AMC frames against a skeleton: a frame number line, then one line
// of values per bone (bones missing from a frame keep their values).
class AmcParser {
 public:
  AmcParser(std::string_view text, std::string_view source,
            const Skeleton& skeleton)
      : text_(text), source_(source), skeleton_(skeleton) {
    const int nb = static_cast<int>(skeleton.bones.size());
    // Column of the first value of the root (-1) and every bone.
    first_col_.resize(nb);
    nch_ = static_cast<int>(skeleton.root_order.size());
    for (int b = 0; b < nb; ++b) {
      first_col_[b] = nch_;
      nch_ += static_cast<int>(skeleton.bones[b].dofs.size());
      by_name_.emplace(skeleton.bones[b].name, b);
    }
    // Which columns are rotations (converted to radians).
    rotation_.assign(nch_, false);
    for (size_t k = 0; k < skeleton.root_order.size(); ++k) {
      rotation_[k] = IsRotation(skeleton.root_order[k]);
    }
    for (int b = 0; b < nb; ++b) {
      for (size_t k = 0; k < skeleton.bones[b].dofs.size(); ++k) {
        rotation_[first_col_[b] + k] = IsRotation(skeleton.bones[b].dofs[k]);
      }
    }
    row_.assign(nch_, 0.0);
    out_.num_channels = nch_;
    degrees_ = skeleton.degrees;
  }

  Status Parse(AmcData* amc) {
    reader_util::LineReader lines(text_);
    std::string_view raw;
    int last_line = 1;
    while (lines.Next(&raw)) {
      const int line = lines.line();
      const std::string_view t = Trim(raw);
      if (t.empty() || t[0] == '#') continue;
      last_line = line;
      if (t[0] == ':') {
        if (in_frame_) {
          return Error(line,
                       "header keyword " + Quote(t) + " after frame data");
        }
        if (EqualsIgnoreCase(t, ":DEGREES")) {
          degrees_ = true;
        } else if (EqualsIgnoreCase(t, ":RADIANS")) {
          degrees_ = false;
        }
        // :FULLY-SPECIFIED and others: nothing to do.
        continue;
      }
      const std::vector<std::string_view> tok = SplitWhitespace(t);
      int64_t number = 0;
      if (tok.size() == 1 && ParseInt64(tok[0], &number)) {
        MOTIONDB_RETURN_IF_ERROR(FrameNumber(number, line));
        continue;
      }
      if (!in_frame_) {
        return Error(line, "expected a frame number, got " + Quote(tok[0]));
      }
      MOTIONDB_RETURN_IF_ERROR(BoneValues(tok, line));
    }
    if (in_frame_) Flush();
    if (out_.frames == 0) {
      return Error(last_line, "no frames (expected a frame number line)");
    }
    *amc = std::move(out_);
    return Status::OK();
  }

 private:
  Status Error(int line, const std::string& message) const {
    return Status::InvalidArgument(std::string(source_) + ":" +
                                   std::to_string(line) + ": " + message);
  }

  void Flush() {
    out_.values.insert(out_.values.end(), row_.begin(), row_.end());
  }

  // A frame number line: ends the previous frame and starts the next.
  Status FrameNumber(int64_t number, int line) {
    if (in_frame_) {
      if (number != last_number_ + 1) {
        return Error(line, "frame " + std::to_string(number) +
                               " follows frame " +
                               std::to_string(last_number_) +
                               " (frame numbers must count up by one)");
      }
      Flush();
    } else {
      out_.first_frame = static_cast<int>(
          std::clamp<int64_t>(number, std::numeric_limits<int>::min(),
                              std::numeric_limits<int>::max()));
    }
    if (out_.frames >= kMaxFrames) {
      return Error(line, "more than " + std::to_string(kMaxFrames) + " frames");
    }
    // Bones missing from a frame keep their values, so frames can be
    // short; but a file of bare frame numbers must not explode.
    const int nb = static_cast<int>(skeleton_.bones.size());
    if ((static_cast<double>(out_.frames) + 1.0) * (nch_ + 3.0 * (nb + 1)) >
        16.0 * static_cast<double>(text_.size()) + (1 << 20)) {
      return Error(line, "too many frames for the file size (" +
                             std::to_string(out_.frames + 1) + " frames of " +
                             std::to_string(nch_) + " values from " +
                             std::to_string(text_.size()) + " bytes)");
    }
    ++out_.frames;
    in_frame_ = true;
    last_number_ = number;
    return Status::OK();
  }

  // "bone v1 v2 ...": the bone's values in the current frame.
  Status BoneValues(const std::vector<std::string_view>& tok, int line) {
    int col = 0;
    size_t count = 0;
    if (EqualsIgnoreCase(tok[0], "root")) {
      col = 0;
      count = skeleton_.root_order.size();
    } else {
      auto it = by_name_.find(tok[0]);
      if (it == by_name_.end()) {
        return Error(line, "unknown bone " + Quote(tok[0]) +
                               " (not in the ASF skeleton)");
      }
      col = first_col_[it->second];
      count = skeleton_.bones[it->second].dofs.size();
    }
    if (tok.size() - 1 != count) {
      return Error(line, Quote(tok[0]) + " needs " + std::to_string(count) +
                             " values, got " + std::to_string(tok.size() - 1));
    }
    for (size_t k = 0; k < count; ++k) {
      double v = 0.0;
      if (!ParseFiniteDouble(tok[k + 1], &v)) {
        return Error(line, "bad number " + Quote(tok[k + 1]));
      }
      if (rotation_[col + k] && degrees_) v *= kDegToRad;
      row_[col + k] = v;
    }
    return Status::OK();
  }

  std::string_view text_;
  std::string_view source_;
  const Skeleton& skeleton_;
  std::vector<int> first_col_;
  int nch_ = 0;
  std::unordered_map<std::string_view, int> by_name_;
  std::vector<bool> rotation_;
  std::vector<double> row_;
  AmcData out_;
  bool degrees_ = true;
  bool in_frame_ = false;
  int64_t last_number_ = 0;
};

}  // namespace

Status ParseAmc(std::string_view text, std::string_view source_name,
                const Skeleton& skeleton, AmcData* amc) {
  text = reader_util::StripBom(text);
  AmcParser parser(text, source_name, skeleton);
  return parser.Parse(amc);
}

namespace {

// Per bone, the frame-independent pieces of the kinematics.
struct BoneKinematics {
  Eigen::Matrix3d c;
  Eigen::Matrix3d c_inv;
  Eigen::Vector3d offset;  // length * direction
};

// Rest pose (all dof values zero) world points: root, then bone ends.
std::vector<Eigen::Vector3d> RestPoints(const Skeleton& s) {
  const int nb = static_cast<int>(s.bones.size());
  std::vector<Eigen::Vector3d> pts(nb + 1);
  pts[0] = s.root_position;
  for (int b : s.fk_order) {
    const Bone& bone = s.bones[b];
    const Eigen::Vector3d& start =
        bone.parent < 0 ? pts[0] : pts[bone.parent + 1];
    pts[b + 1] = start + bone.length * bone.direction;
  }
  return pts;
}

}  // namespace

double InferUnitScaleMm(const Skeleton& skeleton) {
  const std::vector<Eigen::Vector3d> pts = RestPoints(skeleton);
  Eigen::Vector3d lo = pts[0];
  Eigen::Vector3d hi = pts[0];
  for (const Eigen::Vector3d& p : pts) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double h = (hi - lo).maxCoeff();
  if (!(h > 0.0) || !std::isfinite(h)) return 25.4 / skeleton.length_unit;
  const double acclaim = 25.4 / skeleton.length_unit;
  const double height_mm = h * acclaim;
  if (height_mm >= 300.0 && height_mm <= 4000.0) return acclaim;
  // Same thresholds as bvh::InferUnitScaleMm.
  if (h < 4.0) return 1000.0;
  if (h < 50.0) return 25.4 / 0.45;
  if (h < 90.0) return 25.4;
  if (h < 400.0) return 10.0;
  return 1.0;
}

std::vector<std::string> PointNames(const Skeleton& skeleton) {
  std::vector<std::string> names;
  names.reserve(skeleton.bones.size() + 1);
  names.push_back("root");
  for (const Bone& b : skeleton.bones) names.push_back(b.name);
  return names;
}

std::vector<int> PointParents(const Skeleton& skeleton) {
  std::vector<int> parents;
  parents.reserve(skeleton.bones.size() + 1);
  parents.push_back(-1);
  for (const Bone& b : skeleton.bones) parents.push_back(b.parent + 1);
  return parents;
}

void ComputePositions(const Skeleton& s, const AmcData& amc,
                      double unit_scale_mm, Eigen::MatrixXd* positions) {
  const int nb = static_cast<int>(s.bones.size());
  std::vector<BoneKinematics> kin(nb);
  std::vector<int> first_col(nb);
  int col = static_cast<int>(s.root_order.size());
  for (int b = 0; b < nb; ++b) {
    const Bone& bone = s.bones[b];
    kin[b].c = EulerRotation(bone.axis, bone.axis_order);
    kin[b].c_inv = kin[b].c.transpose();
    kin[b].offset = bone.length * bone.direction;
    first_col[b] = col;
    col += static_cast<int>(bone.dofs.size());
  }
  const Eigen::Matrix3d root_c = EulerRotation(s.root_orientation, s.root_axis);
  const Eigen::Matrix3d root_c_inv = root_c.transpose();
  // Root rotation order: the order its rotation channels are listed in.
  std::string root_rot_order;
  for (Dof d : s.root_order) {
    if (IsRotation(d))
      root_rot_order.push_back(static_cast<char>('X' + AxisOf(d)));
  }

  positions->resize(amc.frames, 3 * (nb + 1));
  std::vector<Eigen::Matrix3d> world(nb);
  std::vector<Eigen::Vector3d> end(nb);
  const size_t nch = static_cast<size_t>(amc.num_channels);
  for (int f = 0; f < amc.frames; ++f) {
    const double* row = amc.values.data() + static_cast<size_t>(f) * nch;
    // Root: AMC translations replace the ASF rest position per axis.
    Eigen::Vector3d root_pos = s.root_position;
    Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
    for (size_t k = 0; k < s.root_order.size(); ++k) {
      const Dof d = s.root_order[k];
      if (IsTranslation(d)) {
        root_pos[AxisOf(d)] = row[k];
      } else if (row[k] != 0.0) {
        m = AxisRotation(AxisOf(d), row[k]) * m;
      }
    }
    const Eigen::Matrix3d root_w = root_c * m * root_c_inv;
    for (int b : s.fk_order) {
      const Bone& bone = s.bones[b];
      const BoneKinematics& k = kin[b];
      Eigen::Matrix3d mb = Eigen::Matrix3d::Identity();
      Eigen::Vector3d t = Eigen::Vector3d::Zero();
      double stretch = 0.0;
      for (size_t i = 0; i < bone.dofs.size(); ++i) {
        const double v = row[first_col[b] + i];
        const Dof d = bone.dofs[i];
        if (IsRotation(d)) {
          if (v != 0.0) mb = AxisRotation(AxisOf(d), v) * mb;
        } else if (IsTranslation(d)) {
          t[AxisOf(d)] += v;
        } else {
          stretch += v;
        }
      }
      const Eigen::Matrix3d& parent_w =
          bone.parent < 0 ? root_w : world[bone.parent];
      const Eigen::Vector3d& start =
          bone.parent < 0 ? root_pos : end[bone.parent];
      world[b] = parent_w * k.c * mb * k.c_inv;
      Eigen::Vector3d local = k.offset;
      if (stretch != 0.0) local += stretch * bone.direction;
      if (t.x() != 0.0 || t.y() != 0.0 || t.z() != 0.0) local += k.c * t;
      end[b] = start + world[b] * local;
    }
    positions->block<1, 3>(f, 0) = root_pos.transpose() * unit_scale_mm;
    for (int b = 0; b < nb; ++b) {
      positions->block<1, 3>(f, 3 * (b + 1)) =
          end[b].transpose() * unit_scale_mm;
    }
  }
}

namespace {

Status CheckScale(std::string_view source, const ReadOptions& options) {
  if (!std::isfinite(options.unit_scale_mm) || !std::isfinite(options.fps) ||
      options.fps < 0.0) {
    return Status::InvalidArgument(std::string(source) +
                                   ": unit_scale_mm and fps must be finite, "
                                   "fps >= 0");
  }
  return Status::OK();
}

Status Finish(std::string_view source, const Skeleton& skeleton,
              const AmcData& amc, const ReadOptions& options, Motion* motion) {
  const double scale = options.unit_scale_mm > 0.0 ? options.unit_scale_mm
                                                   : InferUnitScaleMm(skeleton);
  Eigen::MatrixXd positions;
  ComputePositions(skeleton, amc, scale, &positions);
  if (!positions.allFinite()) {
    return Status::InvalidArgument(
        std::string(source) +
        ": bone positions overflow (values too large for the unit scale)");
  }
  motion->source_format = "amc";
  motion->fps = options.fps > 0.0 ? options.fps : kCmuRate;
  motion->point_names = PointNames(skeleton);
  motion->point_parents = PointParents(skeleton);
  motion->positions = std::move(positions);
  AssignBodyParts(motion);
  return Status::OK();
}

}  // namespace

Status ReadAsfAmc(std::string_view amc_text, std::string_view amc_source,
                  std::string_view asf_text, std::string_view asf_source,
                  const ReadOptions& options, Motion* motion) {
  MOTIONDB_RETURN_IF_ERROR(CheckScale(amc_source, options));
  Skeleton skeleton;
  MOTIONDB_RETURN_IF_ERROR(ParseAsf(asf_text, asf_source, &skeleton));
  AmcData amc;
  MOTIONDB_RETURN_IF_ERROR(ParseAmc(amc_text, amc_source, skeleton, &amc));
  return Finish(amc_source, skeleton, amc, options, motion);
}

Status ReadAsfRestPose(std::string_view asf_text, std::string_view asf_source,
                       const ReadOptions& options, Motion* motion) {
  MOTIONDB_RETURN_IF_ERROR(CheckScale(asf_source, options));
  Skeleton skeleton;
  MOTIONDB_RETURN_IF_ERROR(ParseAsf(asf_text, asf_source, &skeleton));
  AmcData amc;
  amc.frames = 1;
  amc.num_channels = static_cast<int>(skeleton.root_order.size());
  for (const Bone& b : skeleton.bones) {
    amc.num_channels += static_cast<int>(b.dofs.size());
  }
  amc.values.assign(static_cast<size_t>(amc.num_channels), 0.0);
  // The rest pose keeps the ASF root position: no translation channels.
  Skeleton rest = skeleton;
  rest.root_order.erase(std::remove_if(rest.root_order.begin(),
                                       rest.root_order.end(), IsTranslation),
                        rest.root_order.end());
  amc.num_channels -=
      static_cast<int>(skeleton.root_order.size() - rest.root_order.size());
  amc.values.resize(static_cast<size_t>(amc.num_channels));
  return Finish(asf_source, rest, amc, options, motion);
}

}  // namespace asf
}  // namespace motiondb
