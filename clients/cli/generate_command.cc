// motiondb generate: new motion played by generator networks fitted to
// stored motions (the Generate RPC), retimed, looped to any length and
// switched from one stored motion to the next, written as positions (mm).
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "clients/cli/client.h"
#include "clients/cli/command_util.h"
#include "clients/cli/commands.h"
#include "clients/cli/position_output.h"
#include "core/base/text.h"
#include "core/model/sequence.h"

namespace motiondb {
namespace cli {

namespace {

struct GenerateFlags {
  std::string motion;
  int segment = 0;
  double tempo = 1.0;
  double seconds = 0.0;
  std::vector<std::string> then;
  double transition = 0.0;
  std::string out;
  int frames_per_chunk = 0;
  ClientFlags client;
  CLI::Option* motion_option = nullptr;
  CLI::Option* segment_option = nullptr;
  CLI::Option* tempo_option = nullptr;
  CLI::Option* seconds_option = nullptr;
  CLI::Option* transition_option = nullptr;
  CLI::Option* out_option = nullptr;
  CLI::Option* chunk_option = nullptr;
};

void AddGenerateFlags(CLI::App* app, GenerateFlags* f) {
  SetUpCommand(
      app, "generate",
      "generate --motion NAME [--segment I] [--tempo X] [--seconds S]\n"
      "           [--then NAME[:I] ...] [--transition SECONDS]\n"
      "           --out FILE.csv|FILE.trc|FILE.c3d [--server HOST:PORT] [--token TOKEN]",
      "Plays generator networks fitted to stored motions: --tempo scales their\n"
      "frequencies, --seconds sets the length (default: the stored duration /\n"
      "tempo), --then continues with other stored motions through the switching\n"
      "module over --transition seconds (default 1). Points are matched by name:\n"
      "the output holds the points every motion has.");
  const double inf = std::numeric_limits<double>::infinity();
  f->motion_option = app->add_option("--motion", f->motion, "stored motion")
                         ->type_name("NAME");
  f->segment_option =
      app->add_option("--segment", f->segment, "fit segment I only (default: whole motion)")
          ->type_name("I")
          ->transform(IntRange(0, 1000000000));
  f->tempo_option = app->add_option("--tempo", f->tempo, "frequency factor in (0, 4]")
                        ->type_name("X")
                        ->transform(NumberRange(-inf, inf));
  f->seconds_option = app->add_option("--seconds", f->seconds, "total length")
                          ->type_name("S")
                          ->transform(NumberRange(-inf, inf));
  app->add_option("--then", f->then, "stored motions played next, in order")
      ->type_name("NAME[:I]")
      ->expected(1, 1000)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  f->transition_option =
      app->add_option("--transition", f->transition, "seconds each switch takes")
          ->type_name("SECONDS")
          ->transform(NumberRange(-inf, inf));
  f->out_option = app->add_option("--out", f->out, "output file (.csv, .trc or .c3d)")
                      ->type_name("FILE");
  f->chunk_option = app->add_option("--frames-per-chunk", f->frames_per_chunk,
                                    "frames per streamed message")
                        ->type_name("N")
                        ->transform(IntRange(1, 4096));
  AddClientFlags(app, &f->client);
}

// "NAME" or "NAME:I" of --then into a request part; "" or an error message.
std::string ParsePart(const std::string& text, v1::GeneratePart* part) {
  const size_t colon = text.rfind(':');
  std::string name = text;
  if (colon != std::string::npos) {
    name = text.substr(0, colon);
    long long segment = 0;
    std::string error;
    if (!ParseIntValue("--then", text.substr(colon + 1), 0, 1000000000, &segment, &error)) {
      return error + " (in '" + text + "'; expected NAME or NAME:SEGMENT)";
    }
    part->set_segment(static_cast<int>(segment));
    part->set_has_segment(true);
  }
  if (name.empty()) return "--then: '" + text + "' has no motion name";
  part->set_motion(name);
  return "";
}

// Checks the flags and fills *req; returns -1, or the exit code after
// reporting a usage error.
int RequestFromFlags(const GenerateFlags& flags, v1::GenerateRequest* req) {
  if (flags.motion_option->count() == 0) {
    return UsageError("generate", "--motion NAME is required");
  }
  if (flags.out_option->count() == 0) return UsageError("generate", "--out FILE is required");
  Status st = CheckPositionsPath("--out", flags.out);
  if (!st.ok()) return ReportStatus("generate", st);
  GenerateSettings settings;
  if (flags.tempo_option->count() > 0) settings.tempo = flags.tempo;
  if (flags.seconds_option->count() > 0) settings.seconds = flags.seconds;
  if (flags.transition_option->count() > 0) settings.transition_s = flags.transition;
  st = ValidateGenerateSettings(settings, {"--tempo", "--seconds", "--transition"});
  if (!st.ok()) return UsageError("generate", st.message());
  if (flags.then.size() + 1 > static_cast<size_t>(kMaxSequenceParts)) {
    return UsageError("generate", "--then: at most " + std::to_string(kMaxSequenceParts - 1) +
                                      " motions may follow --motion");
  }
  v1::GeneratePart* first = req->add_parts();
  first->set_motion(flags.motion);
  if (flags.segment_option->count() > 0) {
    first->set_segment(flags.segment);
    first->set_has_segment(true);
  }
  for (const std::string& text : flags.then) {
    const std::string error = ParsePart(text, req->add_parts());
    if (!error.empty()) return UsageError("generate", error);
  }
  if (flags.tempo_option->count() > 0) req->set_tempo(flags.tempo);
  if (flags.seconds_option->count() > 0) req->set_seconds(flags.seconds);
  if (flags.transition_option->count() > 0) req->set_transition_s(flags.transition);
  if (flags.chunk_option->count() > 0) req->set_frames_per_chunk(flags.frames_per_chunk);
  return -1;
}

struct Generated {
  std::vector<std::string> names;
  double fps = 0.0;
  int total = -1;
  int received = 0;
  Eigen::MatrixXd positions;
  std::vector<v1::GeneratedPart> parts;
};

// Copies one chunk into *gen; returns a protocol error, or "".
std::string AddChunk(const v1::ReconstructChunk& chunk, Generated* gen) {
  if (gen->total < 0) {
    gen->names.assign(chunk.point_names().begin(), chunk.point_names().end());
    gen->fps = chunk.fps();
    gen->total = chunk.total_frames();
    gen->parts.assign(chunk.generated().begin(), chunk.generated().end());
    if (gen->total < 0 || gen->names.empty() || !(gen->fps > 0)) {
      return "first chunk lacks point names, rate or frame count";
    }
    gen->positions.setConstant(gen->total, 3 * static_cast<int>(gen->names.size()),
                               std::numeric_limits<double>::quiet_NaN());
  }
  const int cols = 3 * static_cast<int>(gen->names.size());
  if (chunk.positions_size() % cols != 0) {
    return "chunk of " + std::to_string(chunk.positions_size()) +
           " values is not a whole number of frames";
  }
  const int rows = chunk.positions_size() / cols;
  if (chunk.first_frame() != gen->received || gen->received + rows > gen->total) {
    return "chunk at frame " + std::to_string(chunk.first_frame()) + " out of order";
  }
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) gen->positions(gen->received + r, c) = chunk.positions(r * cols + c);
  }
  gen->received += rows;
  return "";
}

// Streams the generated motion; -1 when every frame arrived, else the exit
// code after reporting the error.
int ReadGenerated(const Client& client, const v1::GenerateRequest& req, Generated* gen) {
  grpc::ClientContext ctx;
  client.Prepare(&ctx);
  std::unique_ptr<grpc::ClientReader<v1::ReconstructChunk>> reader(
      client.stub()->Generate(&ctx, req));
  v1::ReconstructChunk chunk;
  std::string protocol_error;
  while (protocol_error.empty() && reader->Read(&chunk)) {
    protocol_error = AddChunk(chunk, gen);
  }
  if (!protocol_error.empty()) {
    ctx.TryCancel();
    reader->Finish();
    std::cerr << "motiondb generate: bad reply from server: " << protocol_error << "\n";
    return kExitRuntime;
  }
  grpc::Status status = reader->Finish();
  if (!status.ok()) return ReportRpcError(status);
  if (gen->total < 0 || gen->received != gen->total) {
    std::cerr << "motiondb generate: server sent " << gen->received << " of "
              << std::max(gen->total, 0) << " frames\n";
    return kExitRuntime;
  }
  return -1;
}

// Writes next to `path` under a temporary name, then renames, so a failed
// or interrupted write never leaves a partial file at `path`.
Status WriteAtomically(const std::string& path, const Generated& gen) {
  const std::string tmp = path + ".tmp" + std::to_string(getpid()) + "." + LowerExtension(path);
  Status st = WritePositionsFile(tmp, gen.names, gen.fps, gen.positions);
  if (st.ok() && std::rename(tmp.c_str(), path.c_str()) != 0) {
    st = Status::IOError(path + ": cannot rename the written file into place");
  }
  if (!st.ok()) std::remove(tmp.c_str());
  return st;
}

std::string JoinHz(const google::protobuf::RepeatedField<double>& hz) {
  std::string s;
  for (double f : hz) s += (s.empty() ? "" : ", ") + Fixed(f, 3);
  return s;
}

}  // namespace

int RunGenerate(const Args& args) {
  CLI::App app;
  GenerateFlags flags;
  AddGenerateFlags(&app, &flags);
  int rc = ParseCommand(&app, args);
  if (rc >= 0) return rc;
  v1::GenerateRequest req;
  rc = RequestFromFlags(flags, &req);
  if (rc >= 0) return rc;
  std::unique_ptr<Client> client = Connect("generate", flags.client, &rc);
  if (client == nullptr) return rc;
  Generated gen;
  rc = ReadGenerated(*client, req, &gen);
  if (rc >= 0) return rc;
  Status st = WriteAtomically(flags.out, gen);
  if (!st.ok()) {
    std::cerr << "motiondb generate: " << st.message() << "\n";
    return kExitRuntime;
  }
  std::cout << "wrote " << flags.out << ": " << gen.total << " frames, " << gen.names.size()
            << " points at " << Fixed(gen.fps, 3) << " fps\n";
  for (const v1::GeneratedPart& p : gen.parts) {
    std::cout << "part " << p.motion();
    if (p.segment() >= 0) std::cout << ":" << p.segment();
    std::cout << ": frames " << p.first_frame() << ".." << p.end_frame() << ", frequencies ["
              << JoinHz(p.frequencies_hz()) << "] Hz (stored [" << JoinHz(p.stored_frequencies_hz())
              << "])\n";
  }
  return kExitOk;
}

}  // namespace cli
}  // namespace motiondb
