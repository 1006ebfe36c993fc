#include "server/convert.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>
#include <sstream>

#include "core/features/features.h"
#include "core/io/content_hash.h"
#include "core/io/motion_io.h"

namespace motiondb {

namespace {

constexpr int kMaxOscillators = 4;
constexpr int kMaxSatellites = 1024;

std::string KnownBasisNames() {
  std::string names;
  for (BasisKind kind : {BasisKind::kTorus, BasisKind::kPaperRbf,
                         BasisKind::kHarmonic, BasisKind::kPolynomial}) {
    if (!names.empty()) names += ", ";
    names += BasisKindName(kind);
  }
  return names;
}

std::string KnownPartNames() {
  std::string names;
  for (int p = 0; p < kNumBodyParts; ++p) {
    if (!names.empty()) names += ", ";
    names += BodyPartName(p);
  }
  return names;
}

}  // namespace

Status FitOptionsFromProto(const v1::FitSettings& settings, FitOptions* out) {
  FitOptions options;
  if (settings.oscillators() != 0) {
    if (settings.oscillators() < 1 || settings.oscillators() > kMaxOscillators) {
      return Status::InvalidArgument(
          "fit.oscillators must be in 1.." + std::to_string(kMaxOscillators) +
          " (got " + std::to_string(settings.oscillators()) + ")");
    }
    options.oscillators = settings.oscillators();
  }
  if (settings.satellites() != 0) {
    if (settings.satellites() < 1 || settings.satellites() > kMaxSatellites) {
      return Status::InvalidArgument(
          "fit.satellites must be in 1.." + std::to_string(kMaxSatellites) +
          " (got " + std::to_string(settings.satellites()) + ")");
    }
    options.satellites = settings.satellites();
  }
  if (!settings.basis().empty()) {
    BasisKind kind;
    if (!ParseBasisKind(settings.basis(), &kind)) {
      return Status::InvalidArgument("fit.basis: unknown basis '" +
                                     settings.basis() + "' (expected " +
                                     KnownBasisNames() + ")");
    }
    options.basis = kind;
  }
  if (!settings.centers().empty() &&
      !ParseCenterKind(settings.centers(), &options.centers)) {
    return Status::InvalidArgument("fit.centers: unknown centers '" + settings.centers() +
                                   "' (expected harmonic or nonlinear)");
  }
  const std::string& mode = settings.segments();
  if (!mode.empty() && mode != "auto" && mode != "none" && mode != "cuts") {
    return Status::InvalidArgument("fit.segments: unknown mode '" + mode +
                                   "' (expected auto, none or cuts)");
  }
  if (settings.cuts_size() > 0 && !mode.empty() && mode != "cuts") {
    return Status::InvalidArgument("fit.segments is '" + mode +
                                   "' but fit.cuts are given (use 'cuts')");
  }
  if (mode == "cuts" && settings.cuts_size() == 0) {
    return Status::InvalidArgument("fit.segments is 'cuts' but fit.cuts is empty");
  }
  std::vector<int> cuts;
  int previous = 0;
  for (int i = 0; i < settings.cuts_size(); ++i) {
    const int cut = settings.cuts(i);
    if (cut <= previous) {
      return Status::InvalidArgument(
          "fit.cuts must be strictly increasing frame numbers > 0 (cut " +
          std::to_string(i) + " is " + std::to_string(cut) + ")");
    }
    cuts.push_back(cut);
    previous = cut;
  }
  const SegmentsMode segments = !cuts.empty()   ? SegmentsMode::kCuts
                                : mode == "none" ? SegmentsMode::kNone
                                                 : SegmentsMode::kAuto;
  SetSegmentation(segments, cuts,
                  settings.oscillators() != 0 || settings.satellites() != 0, &options);
  *out = std::move(options);
  return Status::OK();
}

Status CheckCutsInRange(const FitOptions& options, const Motion& motion) {
  for (size_t i = 0; i < options.cuts.size(); ++i) {
    if (options.cuts[i] <= 0 || options.cuts[i] >= motion.frames()) {
      return Status::InvalidArgument(
          "fit.cuts: cut " + std::to_string(i) + " (frame " +
          std::to_string(options.cuts[i]) + ") is not inside the motion's " +
          std::to_string(motion.frames()) + " frames");
    }
  }
  return Status::OK();
}

Status QueryOptionsFromProto(const v1::QueryRequest& request, int max_k,
                             QueryOptions* out) {
  QueryOptions options;
  if (request.has_k()) {
    if (request.k() < 1 || request.k() > max_k) {
      return Status::InvalidArgument("k must be in 1.." + std::to_string(max_k) +
                                     " (got " + std::to_string(request.k()) + ")");
    }
    options.k = request.k();
  }
  if (request.offset() < 0) {
    return Status::InvalidArgument("offset must be >= 0 (got " +
                                   std::to_string(request.offset()) + ")");
  }
  options.offset = request.offset();
  for (const auto& [name, weight] : request.weights()) {
    int part = -1;
    if (!ParseBodyPart(name, &part) || part < 0 || part >= kNumBodyParts) {
      return Status::InvalidArgument("weights: unknown body part '" + name +
                                     "' (expected " + KnownPartNames() + ")");
    }
    if (!std::isfinite(weight) || weight < 0) {
      std::ostringstream msg;
      msg << "weights: weight of '" << name
          << "' must be a finite number >= 0 (got " << weight << ")";
      return Status::InvalidArgument(msg.str());
    }
    options.part_weights[part] = weight;
  }
  options.label_filter = request.label_filter();
  options.mirror = request.mirror();
  options.tempo_invariant = request.tempo_invariant();
  *out = std::move(options);
  return Status::OK();
}

void StoredMotionToProto(const StoredMotion& motion, v1::MotionInfo* out) {
  out->Clear();
  out->set_name(motion.name);
  out->set_label(motion.label);
  out->set_source_file(motion.source_file);
  out->set_source_format(motion.source_format);
  // Motions stored before schema version 5 may only have their legacy hash.
  out->set_content_hash(motion.content_hash.empty() ? motion.legacy_hash
                                                    : motion.content_hash);
  out->set_fps(motion.fps);
  out->set_frames(motion.frames);
  for (size_t i = 0; i < motion.point_names.size(); ++i) {
    out->add_point_names(motion.point_names[i]);
    const int part = i < motion.point_parts.size() ? motion.point_parts[i] : -1;
    if (part >= 0 && part < kNumBodyParts) {
      (*out->mutable_body_parts())[BodyPartName(part)].add_names(
          motion.point_names[i]);
    }
  }
  for (int parent : motion.point_parents) out->add_point_parents(parent);
  const MotionModel& model = motion.model;
  if (!model.segments.empty()) {
    const BasisSpec& basis = model.segments.front().basis;
    out->set_basis(BasisKindName(basis.kind));
    out->set_oscillators(basis.oscillators);
    out->set_satellites(basis.satellites());
    out->set_centers(CenterKindName(basis.centers));
  }
  for (size_t s = 0; s < model.segments.size(); ++s) {
    const SegmentModel& seg = model.segments[s];
    v1::SegmentInfo* info = out->add_segments();
    info->set_index(static_cast<int>(s));
    info->set_start(seg.start);
    info->set_end(seg.end);
    for (double f : seg.frequencies_hz) info->add_frequencies_hz(f);
    info->set_relative_error(seg.relative_error);
    info->set_rmse_mm(seg.rmse_mm);
    info->set_mpjpe_mm(seg.mpjpe_mm);
    info->set_oscillators(seg.basis.oscillators);
    info->set_satellites(seg.basis.satellites());
    if (motion.fps > 0) {
      info->set_start_s(seg.start / motion.fps);
      info->set_end_s(seg.end / motion.fps);
    }
    if (s < motion.segment_features.size()) {
      for (float v : motion.segment_features[s]) info->add_features(v);
    }
  }
  out->set_relative_error(model.relative_error);
  out->set_mpjpe_mm(model.mpjpe_mm);
  out->set_created_unix(motion.created_unix);
  out->set_segment_count(static_cast<int>(model.segments.size()));
  out->set_point_count(static_cast<int>(motion.point_names.size()));
  out->set_segmentation(motion.segmentation);
  out->set_has_source(motion.has_source);
}

void SummaryToProto(const MotionSummary& summary, v1::MotionInfo* out) {
  out->Clear();
  out->set_name(summary.name);
  out->set_label(summary.label);
  out->set_source_file(summary.source_file);
  out->set_source_format(summary.source_format);
  out->set_content_hash(summary.content_hash);
  if (summary.segments > 0) {
    out->set_basis(BasisKindName(summary.basis.kind));
    out->set_oscillators(summary.basis.oscillators);
    out->set_satellites(summary.basis.satellites());
    out->set_centers(CenterKindName(summary.basis.centers));
  }
  out->set_fps(summary.fps);
  out->set_frames(summary.frames);
  out->set_relative_error(summary.relative_error);
  out->set_mpjpe_mm(summary.mpjpe_mm);
  out->set_created_unix(summary.created_unix);
  out->set_segment_count(summary.segments);
  out->set_point_count(summary.points);
  out->set_segmentation(summary.segmentation);
  out->set_has_source(summary.has_source);
}

void HitToProto(const QueryHit& hit, v1::QueryHit* out) {
  out->set_motion(hit.motion);
  out->set_segment(hit.segment);
  out->set_distance(hit.distance);
  out->set_label(hit.label);
  for (int p = 0; p < kNumBodyParts; ++p) {
    (*out->mutable_part_distances())[BodyPartName(p)] = hit.part_distances[p];
  }
  out->set_start(hit.start);
  out->set_end(hit.end);
  out->set_start_s(hit.start_s);
  out->set_end_s(hit.end_s);
  out->set_mirrored(hit.mirrored);
}

namespace {

std::string FloatText(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

}  // namespace

Status FramesUpload::Start(const v1::FramesHeader& header, int64_t max_frames,
                           int64_t max_bytes) {
  if (header.point_names_size() == 0) {
    return Status::InvalidArgument("frames.point_names must not be empty");
  }
  std::set<std::string> seen;
  for (int i = 0; i < header.point_names_size(); ++i) {
    const std::string& name = header.point_names(i);
    if (name.empty()) {
      return Status::InvalidArgument("frames.point_names[" + std::to_string(i) +
                                     "] is empty");
    }
    if (!seen.insert(name).second) {
      return Status::InvalidArgument("frames.point_names[" + std::to_string(i) +
                                     "]: '" + name + "' is named twice");
    }
  }
  if (!std::isfinite(header.fps()) || header.fps() <= 0) {
    return Status::InvalidArgument(
        "frames.fps must be a finite number > 0 (got " +
        FloatText(header.fps()) + ")");
  }
  if (header.frames() <= 0) {
    return Status::InvalidArgument("frames.frames must be > 0 (got " +
                                   std::to_string(header.frames()) + ")");
  }
  if (header.frames() > max_frames) {
    return Status::ResourceExhausted(
        "frames.frames: " + std::to_string(header.frames()) +
        " frames exceed the limit of " + std::to_string(max_frames) +
        " frames per motion (max_frames)");
  }
  const int64_t bytes = int64_t{header.frames()} * header.point_names_size() *
                        3 * static_cast<int64_t>(sizeof(float));
  if (bytes > max_bytes) {
    return Status::ResourceExhausted(
        "frames: " + std::to_string(header.frames()) + " frames of " +
        std::to_string(header.point_names_size()) + " points are " +
        std::to_string(bytes) + " bytes, over the limit of " +
        std::to_string(max_bytes) + " bytes (max_upload_bytes)");
  }
  names_.assign(header.point_names().begin(), header.point_names().end());
  fps_ = header.fps();
  frames_ = header.frames();
  received_ = 0;
  values_.clear();
  values_.reserve(static_cast<size_t>(frames_ * 3 * names_.size()));
  return Status::OK();
}

Status FramesUpload::Add(const v1::FrameChunk& chunk, int chunk_index) {
  const std::string where = "frames chunk " + std::to_string(chunk_index);
  const int64_t per_frame = 3 * static_cast<int64_t>(names_.size());
  const int64_t n = chunk.positions_size();
  if (n == 0) return Status::InvalidArgument(where + ": no positions");
  if (n % per_frame != 0) {
    return Status::InvalidArgument(
        where + ": " + std::to_string(n) +
        " values is not a whole number of frames (" +
        std::to_string(per_frame) + " values per frame: x, y, z of " +
        std::to_string(names_.size()) + " points)");
  }
  const int64_t frames = n / per_frame;
  if (received_ + frames > frames_) {
    return Status::InvalidArgument(
        where + ": brings the upload to " + std::to_string(received_ + frames) +
        " frames, more than frames.frames (" + std::to_string(frames_) + ")");
  }
  static const char* const kAxis[3] = {"x", "y", "z"};
  for (int64_t f = 0; f < frames; ++f) {
    for (size_t p = 0; p < names_.size(); ++p) {
      const int64_t base = f * per_frame + 3 * static_cast<int64_t>(p);
      int nans = 0;
      for (int a = 0; a < 3; ++a) {
        const float v = chunk.positions(static_cast<int>(base + a));
        if (std::isinf(v)) {
          return Status::InvalidArgument(
              where + ": frame " + std::to_string(received_ + f) + ", point '" +
              names_[p] + "' (index " + std::to_string(p) + "): " + kAxis[a] +
              " is " + (v > 0 ? "inf" : "-inf") +
              "; only NaN (in all of x, y, z) marks a missing sample");
        }
        if (std::isnan(v)) ++nans;
      }
      if (nans != 0 && nans != 3) {
        return Status::InvalidArgument(
            where + ": frame " + std::to_string(received_ + f) + ", point '" +
            names_[p] + "' (index " + std::to_string(p) + "): " +
            std::to_string(nans) +
            " of x, y, z are NaN; a missing sample is NaN in all three");
      }
    }
  }
  values_.insert(values_.end(), chunk.positions().begin(),
                 chunk.positions().end());
  received_ += frames;
  return Status::OK();
}

Status FramesUpload::Finish(const std::string& name, Motion* motion,
                            UploadHashes* hashes) {
  if (received_ != frames_) {
    return Status::InvalidArgument(
        "frames: received " + std::to_string(received_) +
        " frames but frames.frames is " + std::to_string(frames_));
  }
  const int64_t cols = 3 * static_cast<int64_t>(names_.size());
  Motion m;
  m.name = name;
  m.source_format = "frames";
  m.fps = fps_;
  m.point_names = names_;
  m.positions.resize(frames_, cols);
  for (int64_t f = 0; f < frames_; ++f) {
    for (int64_t c = 0; c < cols; ++c) {
      m.positions(f, c) = values_[static_cast<size_t>(f * cols + c)];
    }
  }
  AssignBodyParts(&m);
  char fps_text[64];
  std::snprintf(fps_text, sizeof(fps_text), "%.17g", fps_);
  std::string hashed = std::string("frames:") + fps_text + "\n";
  for (const std::string& n : names_) hashed += n + "\n";
  // Little-endian float32, as on the wire (protobuf's fixed32 encoding).
  const size_t start = hashed.size();
  hashed.resize(start + values_.size() * 4);
  for (size_t i = 0; i < values_.size(); ++i) {
    uint32_t bits = 0;
    std::memcpy(&bits, &values_[i], 4);
    for (int b = 0; b < 4; ++b) {
      hashed[start + 4 * i + b] = static_cast<char>((bits >> (8 * b)) & 0xff);
    }
  }
  hashes->content = ContentHash(hashed);
  hashes->legacy = LegacyContentHash(hashed);
  *motion = std::move(m);
  std::vector<float>().swap(values_);
  return Status::OK();
}

namespace {
constexpr char kPageTokenPrefix[] = "p1.";
}  // namespace

std::string EncodePageToken(const std::string& last_name) {
  static const char kHex[] = "0123456789abcdef";
  std::string token = kPageTokenPrefix;
  for (unsigned char c : last_name) {
    token += kHex[c >> 4];
    token += kHex[c & 15];
  }
  return token;
}

bool DecodePageToken(const std::string& token, std::string* last_name) {
  last_name->clear();
  if (token.empty()) return true;
  const std::string prefix = kPageTokenPrefix;
  if (token.compare(0, prefix.size(), prefix) != 0) return false;
  const size_t digits = token.size() - prefix.size();
  if (digits == 0 || digits % 2 != 0) return false;
  auto nibble = [](char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
  };
  for (size_t i = prefix.size(); i < token.size(); i += 2) {
    const int hi = nibble(token[i]), lo = nibble(token[i + 1]);
    if (hi < 0 || lo < 0) return false;
    *last_name += static_cast<char>(hi * 16 + lo);
  }
  return true;
}

}  // namespace motiondb
