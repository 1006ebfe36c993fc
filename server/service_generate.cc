// MotionDbService::Generate: generator networks fitted to stored motions'
// kept recordings, retimed, looped and switched (core/model/sequence.h).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/model/generator.h"
#include "core/model/sequence.h"
#include "server/service.h"
#include "server/service_internal.h"

namespace motiondb {

namespace {

grpc::Status NotFound(const std::string& message) {
  return grpc::Status(grpc::StatusCode::NOT_FOUND, message);
}

// The request's numbers, checked; names are the request's fields.
grpc::Status CheckGenerateRequest(const v1::GenerateRequest& req, GenerateSettings* settings) {
  if (req.parts_size() < 1) return Invalid("parts: at least one motion is required");
  if (req.parts_size() > kMaxSequenceParts)
    return Invalid("parts: at most " + std::to_string(kMaxSequenceParts) + " motions (got " +
                   std::to_string(req.parts_size()) + ")");
  for (int p = 0; p < req.parts_size(); ++p) {
    const v1::GeneratePart& part = req.parts(p);
    if (part.motion().empty())
      return Invalid("parts[" + std::to_string(p) + "].motion: a name is required");
    if (part.has_segment() && part.segment() < 0)
      return Invalid("parts[" + std::to_string(p) + "].segment must be >= 0");
  }
  int frames_per_chunk = 0;
  grpc::Status chunking = ResolveFramesPerChunk(req.frames_per_chunk(), &frames_per_chunk);
  if (!chunking.ok()) return chunking;
  if (req.has_tempo()) settings->tempo = req.tempo();
  if (req.has_seconds()) settings->seconds = req.seconds();
  if (req.has_transition_s()) settings->transition_s = req.transition_s();
  Status st = ValidateGenerateSettings(*settings, GenerateFieldNames());
  return st.ok() ? grpc::Status::OK : ToGrpcStatus(st);
}

// A part's source: the kept recording, or one segment's frames of it.
// The part's recording (its segment's frames when one is named) and the
// centers its stored network was fitted with, which its generator takes on.
grpc::Status LoadPart(MotionStore* store, const v1::GeneratePart& part, Motion* source,
                      CenterKind* centers) {
  StoredMotion stored;
  Status st = store->GetRecording(part.motion(), &stored, source);
  if (!st.ok()) return ToGrpcStatus(st);
  *centers = stored.model.segments.empty() ? CenterKind::kHarmonic
                                           : stored.model.segments.front().basis.centers;
  if (!part.has_segment()) return grpc::Status::OK;
  const int nseg = static_cast<int>(stored.model.segments.size());
  if (part.segment() >= nseg)
    return NotFound("motion '" + part.motion() + "' has no segment " +
                    std::to_string(part.segment()) + " (it has " + std::to_string(nseg) +
                    " segment(s))");
  const SegmentModel& seg = stored.model.segments[part.segment()];
  const int end = std::min(seg.end, source->frames());
  const int start = std::clamp(seg.start, 0, end);
  Eigen::MatrixXd frames = source->positions.middleRows(start, end - start);
  source->positions = std::move(frames);
  return grpc::Status::OK;
}

// Restricts every source to the points they all have (matched by name).
grpc::Status MatchPoints(std::vector<Motion>* sources) {
  std::vector<std::vector<std::string>> sets;
  for (const Motion& m : *sources) sets.push_back(m.point_names);
  const std::vector<std::string> shared = SharedPointNames(sets);
  if (shared.empty())
    return Invalid("motions '" + sources->front().name + "' and '" + sources->back().name +
                   "' share no point names; generate matches points by name");
  for (Motion& m : *sources) {
    if (m.point_names == shared) continue;
    Motion subset;
    Status st = SelectPoints(m, shared, &subset);
    if (!st.ok()) return ToGrpcStatus(st);
    m = std::move(subset);
  }
  return grpc::Status::OK;
}

// Output frames: `seconds`, or the sources' duration / tempo.
grpc::Status OutputFrames(const std::vector<Motion>& sources, const GenerateSettings& settings,
                          double tempo, int* frames) {
  const double fps = sources.front().fps;
  double seconds = 0.0;
  for (const Motion& m : sources) seconds += m.duration_s();
  seconds /= tempo;
  std::string field = "seconds";
  if (settings.seconds.has_value()) {
    seconds = *settings.seconds;
  } else {
    field = "seconds (unset: the recorded duration / tempo)";
  }
  Status st = CheckGenerateSeconds(field, seconds, fps);
  if (!st.ok()) return ToGrpcStatus(st);
  *frames = std::max(1, ExtraFrames(seconds, fps));
  return grpc::Status::OK;
}

void FillGeneratedParts(const v1::GenerateRequest& req, const std::vector<GeneratorModel>& models,
                        const std::vector<PartSpan>& spans, double tempo,
                        v1::ReconstructChunk* chunk) {
  for (size_t p = 0; p < models.size(); ++p) {
    v1::GeneratedPart* g = chunk->add_generated();
    g->set_motion(req.parts(p).motion());
    g->set_segment(req.parts(p).has_segment() ? req.parts(p).segment() : -1);
    for (double f : models[p].rhythm.frequencies_hz) {
      g->add_frequencies_hz(f * tempo);
      g->add_stored_frequencies_hz(f);
    }
    g->set_first_frame(spans[p].first_frame);
    g->set_end_frame(spans[p].end_frame);
    g->set_switch_start(spans[p].switch_start);
    g->set_switch_end(spans[p].switch_end);
  }
}

}  // namespace

grpc::Status MotionDbService::Generate(grpc::ServerContext* ctx,
                                       const v1::GenerateRequest* request,
                                       grpc::ServerWriter<v1::ReconstructChunk>* writer) {
  return Guarded([&] { return GenerateImpl(ctx, request, writer); });
}

grpc::Status MotionDbService::FitGenerators(grpc::ServerContext* ctx,
                                            const std::vector<Motion>& sources,
                                            const std::vector<CenterKind>& centers,
                                            std::vector<GeneratorModel>* models) {
  models->assign(sources.size(), GeneratorModel());
  grpc::Status permit = AcquireFitPermit(ctx);
  if (!permit.ok()) return permit;
  SemaphorePermit hold(&fit_permits_);
  for (size_t p = 0; p < sources.size(); ++p) {
    if (CallEnded(ctx)) return EndedStatus(ctx);
    Status st = fit_pool_->Run(
        [&] {
          FitOptions options = GenerateFitOptions();
          options.centers = centers[p];
          return FitGenerator(sources[p], options, &(*models)[p]);
        });
    if (!st.ok()) return ToGrpcStatus(st);
  }
  return grpc::Status::OK;
}

grpc::Status MotionDbService::GenerateImpl(grpc::ServerContext* ctx,
                                           const v1::GenerateRequest* request,
                                           grpc::ServerWriter<v1::ReconstructChunk>* writer) {
  grpc::Status status = CheckCall(ctx);
  if (!status.ok()) return status;
  StreamSlot slot(&active_streams_, options_.max_concurrent_streams);
  if (!slot.status().ok()) return slot.status();
  GenerateSettings settings;
  status = CheckGenerateRequest(*request, &settings);
  if (!status.ok()) return status;
  const double tempo = settings.tempo.value_or(1.0);

  std::vector<Motion> sources(request->parts_size());
  std::vector<CenterKind> centers(request->parts_size());
  for (int p = 0; p < request->parts_size(); ++p) {
    status = LoadPart(store_, request->parts(p), &sources[p], &centers[p]);
    if (!status.ok()) return status;
  }
  status = MatchPoints(&sources);
  if (!status.ok()) return status;
  int total = 0;
  status = OutputFrames(sources, settings, tempo, &total);
  if (!status.ok()) return status;

  std::vector<GeneratorModel> models;
  status = FitGenerators(ctx, sources, centers, &models);
  if (!status.ok()) return status;
  std::vector<double> durations;
  for (const Motion& m : sources) durations.push_back(m.duration_s());
  const std::vector<int> shares = ShareFrames(total, durations);
  std::vector<SequencePart> parts;
  for (size_t p = 0; p < models.size(); ++p) parts.push_back({&models[p], shares[p]});
  SequenceOptions options;
  options.tempo = tempo;
  options.transition_s = settings.transition_s.value_or(kDefaultTransitionSeconds);
  Eigen::MatrixXd positions;
  std::vector<PartSpan> spans;
  Status st = PlaySequence(parts, options, &positions, &spans);
  if (!st.ok()) return ToGrpcStatus(st);
  if (CallEnded(ctx)) return EndedStatus(ctx);

  v1::ReconstructChunk header;
  for (const std::string& name : sources.front().point_names) header.add_point_names(name);
  header.set_fps(sources.front().fps);
  FillGeneratedParts(*request, models, spans, tempo, &header);
  int frames_per_chunk = 0;
  grpc::Status chunking = ResolveFramesPerChunk(request->frames_per_chunk(), &frames_per_chunk);
  if (!chunking.ok()) return chunking;
  return StreamPositionChunks(ctx, std::move(header), positions, 0, frames_per_chunk, writer);
}

}  // namespace motiondb
