#include "server/convert.h"

#include <cmath>
#include <sstream>

#include "core/features.h"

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
  int previous = 0;
  for (int i = 0; i < settings.cuts_size(); ++i) {
    const int cut = settings.cuts(i);
    if (cut <= previous) {
      return Status::InvalidArgument(
          "fit.cuts must be strictly increasing frame numbers > 0 (cut " +
          std::to_string(i) + " is " + std::to_string(cut) + ")");
    }
    options.cuts.push_back(cut);
    previous = cut;
  }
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
  *out = std::move(options);
  return Status::OK();
}

void StoredMotionToProto(const StoredMotion& motion, v1::MotionInfo* out) {
  out->Clear();
  out->set_name(motion.name);
  out->set_label(motion.label);
  out->set_source_file(motion.source_file);
  out->set_source_format(motion.source_format);
  out->set_content_hash(motion.content_hash);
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
  const MotionModel& model = motion.model;
  if (!model.segments.empty()) {
    const BasisSpec& basis = model.segments.front().basis;
    out->set_basis(BasisKindName(basis.kind));
    out->set_oscillators(basis.oscillators);
    out->set_satellites(basis.satellites());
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
    if (s < motion.segment_features.size()) {
      for (float v : motion.segment_features[s]) info->add_features(v);
    }
  }
  out->set_relative_error(model.relative_error);
  out->set_mpjpe_mm(model.mpjpe_mm);
  out->set_created_unix(motion.created_unix);
  out->set_segment_count(static_cast<int>(model.segments.size()));
  out->set_point_count(static_cast<int>(motion.point_names.size()));
}

void SummaryToProto(const MotionSummary& summary, v1::MotionInfo* out) {
  out->Clear();
  out->set_name(summary.name);
  out->set_label(summary.label);
  out->set_source_file(summary.source_file);
  out->set_fps(summary.fps);
  out->set_frames(summary.frames);
  out->set_relative_error(summary.relative_error);
  out->set_mpjpe_mm(summary.mpjpe_mm);
  out->set_created_unix(summary.created_unix);
  out->set_segment_count(summary.segments);
  out->set_point_count(summary.points);
}

void HitToProto(const QueryHit& hit, v1::QueryHit* out) {
  out->set_motion(hit.motion);
  out->set_segment(hit.segment);
  out->set_distance(hit.distance);
  out->set_label(hit.label);
  for (int p = 0; p < kNumBodyParts; ++p) {
    (*out->mutable_part_distances())[BodyPartName(p)] = hit.part_distances[p];
  }
}

std::string BaseName(const std::string& file_name) {
  const size_t slash = file_name.find_last_of("/\\");
  return slash == std::string::npos ? file_name : file_name.substr(slash + 1);
}

}  // namespace motiondb
