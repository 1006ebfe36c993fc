// GenerateSynthBvh and WriteSynthCorpus: the seeded draws, the per-frame
// pose with noise and root placement, BVH text and the corpus files.
#include "core/synth/synth.h"

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "core/synth/synth_internal.h"

namespace motiondb {
namespace {

using namespace synth_internal;  // NOLINT: the generator's own vocabulary

uint64_t HashName(const std::string& s) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a
  for (unsigned char ch : s) {
    h ^= ch;
    h *= 1099511628211ull;
  }
  return h;
}

// ---------------------------------------------------------------------------
// Smooth noise: a few slow sinusoids per channel.

struct Wobble {
  double amp[3], freq[3], phase[3];
  void Init(Rng* rng, double total_deg) {
    double w[3], sum = 0;
    for (int i = 0; i < 3; ++i) {
      w[i] = rng->Uniform(0.3, 1.0);
      sum += w[i];
      freq[i] = rng->Uniform(0.12, 0.9);
      phase[i] = rng->Uniform(0, kTwoPi);
    }
    for (int i = 0; i < 3; ++i) amp[i] = total_deg * w[i] / sum;
  }
  double At(double t) const {
    double v = 0;
    for (int i = 0; i < 3; ++i)
      v += amp[i] * std::sin(kTwoPi * freq[i] * t + phase[i]);
    return v;
  }
};

// ---------------------------------------------------------------------------
// BVH text.

void AppendNumber(double v, std::string* out) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), "%.4f", v);
  if (std::string_view(buf) == "-0.0000") {
    out->append("0.0000");
  } else {
    out->append(buf);
  }
}

void AppendJoint(int j, int depth, std::string* out) {
  const std::string indent(depth, '\t');
  const JointDef& d = kJoints[j];
  out->append(indent).append(d.parent < 0 ? "ROOT " : "JOINT ").append(d.name);
  out->append("\n").append(indent).append("{\n");
  out->append(indent).append("\tOFFSET ");
  for (int i = 0; i < 3; ++i) {
    if (i) out->push_back(' ');
    AppendNumber(d.offset[i], out);
  }
  out->append("\n").append(indent);
  out->append(d.parent < 0 ? "\tCHANNELS 6 Xposition Yposition Zposition "
                             "Zrotation Yrotation Xrotation\n"
                           : "\tCHANNELS 3 Zrotation Yrotation Xrotation\n");
  for (int c = j + 1; c < kNumJoints; ++c) {
    if (kJoints[c].parent == j) AppendJoint(c, depth + 1, out);
  }
  if (d.end_site) {
    out->append(indent).append("\tEnd Site\n");
    out->append(indent).append("\t{\n");
    out->append(indent).append("\t\tOFFSET ");
    for (int i = 0; i < 3; ++i) {
      if (i) out->push_back(' ');
      AppendNumber(d.end[i], out);
    }
    out->append("\n").append(indent).append("\t}\n");
  }
  out->append(indent).append("}\n");
}

bool Finite(double v) { return std::isfinite(v); }

constexpr long kMaxFrames = 1000000;  // ~0.6 GB of text

Status CheckStride(const StyleDef& def, double stride) {
  if (!Finite(stride) || stride < def.min_stride || stride > def.max_stride) {
    char buf[160];
    std::snprintf(buf, sizeof(buf),
                  "synth: stride %g out of range [%g, %g] for style \"%s\"",
                  stride, def.min_stride, def.max_stride, def.name);
    return Status::InvalidArgument(buf);
  }
  return Status::OK();
}

Status CheckFps(double fps) {
  if (!Finite(fps) || fps < 1 || fps > 1000) {
    return Status::InvalidArgument("synth: fps " + std::to_string(fps) +
                                   " out of range [1, 1000]");
  }
  return Status::OK();
}

Status UnknownStyle(const std::string& name) {
  return Status::InvalidArgument("synth: unknown style \"" + name +
                                 "\" (styles: " + StyleList() + ")");
}

// Checks GenerateSynthBvh's arguments; sets *def and the frame count.
Status CheckMotionArgs(const std::string& style, double tempo_hz,
                       double stride, double seconds, double fps,
                       const StyleDef** def, long* frames) {
  *def = FindStyle(style);
  if (*def == nullptr) return UnknownStyle(style);
  if (!Finite(tempo_hz) || tempo_hz <= 0 || tempo_hz > 10) {
    return Status::InvalidArgument("synth: tempo_hz " +
                                   std::to_string(tempo_hz) +
                                   " out of range (0, 10]");
  }
  MOTIONDB_RETURN_IF_ERROR(CheckStride(**def, stride));
  MOTIONDB_RETURN_IF_ERROR(CheckFps(fps));
  if (!Finite(seconds) || seconds <= 0 || seconds > 3600) {
    return Status::InvalidArgument("synth: seconds " + std::to_string(seconds) +
                                   " out of range (0, 3600]");
  }
  *frames = std::lround(seconds * fps);
  if (*frames < 2 || *frames > kMaxFrames) {
    return Status::InvalidArgument(
        "synth: " + std::to_string(seconds) + " s at " + std::to_string(fps) +
        " fps is " + std::to_string(*frames) + " frames, outside [2, " +
        std::to_string(kMaxFrames) + "]");
  }
  return Status::OK();
}

bool IsLegJoint(int j) {
  return (j >= kLeftUpLeg && j <= kLeftToeBase) ||
         (j >= kRightUpLeg && j <= kRightToeBase);
}

// Every random draw of one motion; Draw takes them in a fixed order.
struct MotionDraws {
  double phase0, heading, start_x, start_z;
  int side;
  double drift_cycles, drift_hz, drift_phase;
  double env_hz, env_phase;
  std::array<std::array<Wobble, 3>, kNumJoints> noise;
  uint64_t step_seed;
};

void Draw(uint64_t seed, const std::string& style, MotionDraws* d) {
  Rng rng(seed ^ HashName(style));
  d->phase0 = rng.Uniform();
  d->heading = rng.Uniform(-180, 180);
  d->start_x = rng.Uniform(-100, 100);
  d->start_z = rng.Uniform(-100, 100);
  d->side = rng.Uniform() < 0.5 ? 1 : -1;
  d->drift_cycles = rng.Uniform(0.005, 0.02);
  d->drift_hz = rng.Uniform(0.05, 0.2);
  d->drift_phase = rng.Uniform(0, kTwoPi);
  d->env_hz = rng.Uniform(0.05, 0.25);
  d->env_phase = rng.Uniform(0, kTwoPi);
  for (int j = 0; j < kNumJoints; ++j) {
    for (int axis = 0; axis < 3; ++axis) {
      const double total_deg = j == kHips ? 1.5 : IsLegJoint(j) ? 0.6 : 1.0;
      d->noise[j][axis].Init(&rng, total_deg);
    }
  }
  d->step_seed = rng.Next();
}

void AppendBvhHeader(long frames, double fps, std::string* out) {
  out->clear();
  out->reserve(2048 + static_cast<size_t>(frames) * (3 * kNumJoints + 3) * 9);
  out->append("HIERARCHY\n");
  AppendJoint(kHips, 0, out);
  out->append("MOTION\nFrames: ").append(std::to_string(frames)).append("\n");
  char buf[64];
  std::snprintf(buf, sizeof(buf), "Frame Time: %.8f\n", 1.0 / fps);
  out->append(buf);
}

void AppendFrame(const Eigen::Vector3d& root, double yaw, const Pose& pose,
                 std::string* out) {
  AppendNumber(root.x(), out);
  out->push_back(' ');
  AppendNumber(root.y(), out);
  out->push_back(' ');
  AppendNumber(root.z(), out);
  out->append(" 0.0000 ");
  AppendNumber(yaw, out);
  out->append(" 0.0000");
  for (int j = 1; j < kNumJoints; ++j) {
    out->push_back(' ');
    AppendNumber(pose.rot[j].z, out);
    out->push_back(' ');
    AppendNumber(pose.rot[j].y, out);
    out->push_back(' ');
    AppendNumber(pose.rot[j].x, out);
  }
  out->push_back('\n');
}

// The frames of one motion, made in order (non-gait styles anchor the feet
// against the previous frame).
class MotionMaker {
 public:
  MotionMaker(const StyleDef& def, double tempo_hz, double stride,
              const MotionDraws& draws)
      : def_(def), tempo_hz_(tempo_hz), stride_(stride), d_(draws) {
    params_.tempo_hz = tempo_hz;
    params_.side = d_.side;
    params_.amp = def.gait ? stride / def.nominal_stride : stride;
    params_.amp = std::clamp(params_.amp, 0.5, 1.5);
    base_amp_ = params_.amp;
    gait_ = def.gait ? *def.gait : Gait();
    if (def.gait) {
      gait_.duty = std::clamp(gait_.contact / (stride * 100), gait_.min_duty,
                              gait_.max_duty);
    }
    start_ = Eigen::Vector3d(d_.start_x, 0, d_.start_z);
    heading_rot_ = RotY(d_.heading);
    root_ = start_;
  }

  // Appends frame f (at time t) to *out.
  void AppendNext(long f, double t, std::string* out) {
    const double c =
        tempo_hz_ * t + d_.phase0 +
        d_.drift_cycles * std::sin(kTwoPi * d_.drift_hz * t + d_.drift_phase);
    params_.amp = base_amp_ * (1 + 0.04 * std::sin(kTwoPi * d_.env_hz * t +
                                                d_.env_phase));
    Pose pose;
    def_.pose(params_, c, &pose);
    for (int j = 1; j < kNumJoints; ++j) {
      // Gait legs come from inverse kinematics below.
      if (def_.gait && IsLegJoint(j)) continue;
      pose.rot[j].z += d_.noise[j][0].At(t);
      pose.rot[j].y += d_.noise[j][1].At(t);
      pose.rot[j].x += d_.noise[j][2].At(t);
    }
    pose.yaw += d_.noise[kHips][1].At(t);
    const double yaw = d_.heading + pose.yaw;
    if (def_.gait) {
      const Eigen::Vector3d ground = PlaceGaitLegs(
          gait_, c, params_.amp, stride_ * 100, d_.step_seed, &pose);
      root_ = start_ + heading_rot_ * ground;
    } else {
      FootPoints feet;
      FeetOf(pose, RotY(yaw), &feet);
      root_.y() = -FloorContact(feet) + pose.lift;
      if (f > 0) {
        const double wl = LowerFootWeight(feet);
        root_ -= wl * ContactSlip(prev_, feet, 0) +
                 (1 - wl) * ContactSlip(prev_, feet, 1);
      }
      prev_ = feet;
    }
    AppendFrame(root_, yaw, pose, out);
  }

 private:
  const StyleDef& def_;
  const double tempo_hz_, stride_;
  const MotionDraws& d_;
  StyleParams params_;
  double base_amp_;
  Gait gait_;
  Eigen::Vector3d start_;
  Eigen::Matrix3d heading_rot_;
  Eigen::Vector3d root_;
  FootPoints prev_;
};

}  // namespace

Status GenerateSynthBvh(const std::string& style, double tempo_hz,
                        double stride, double seconds, double fps,
                        uint64_t seed, std::string* bvh_text) {
  if (bvh_text == nullptr) {
    return Status::InvalidArgument("synth: bvh_text is null");
  }
  const StyleDef* def = nullptr;
  long frames = 0;
  MOTIONDB_RETURN_IF_ERROR(
      CheckMotionArgs(style, tempo_hz, stride, seconds, fps, &def, &frames));
  MotionDraws draws;
  Draw(seed, style, &draws);
  AppendBvhHeader(frames, fps, bvh_text);
  MotionMaker maker(*def, tempo_hz, stride, draws);
  for (long f = 0; f < frames; ++f) maker.AppendNext(f, f / fps, bvh_text);
  return Status::OK();
}

namespace {

Status WriteFileAtomically(const std::string& path, const std::string& data) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream file(tmp, std::ios::binary | std::ios::trunc);
    if (!file) return Status::IOError("synth: cannot create " + tmp);
    file.write(data.data(), static_cast<std::streamsize>(data.size()));
    file.close();
    if (!file) return Status::IOError("synth: cannot write " + tmp);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    return Status::IOError("synth: cannot rename " + tmp + " to " + path);
  }
  return Status::OK();
}

Status MakeDirs(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir, ec)) {
    return Status::IOError("synth: cannot create directory " + dir + ": " +
                           ec.message());
  }
  return Status::OK();
}

double Round4(double v) { return std::round(v * 1e4) / 1e4; }

namespace fs = std::filesystem;

// Checks WriteSynthCorpus's options and resolves the style names.
Status CheckCorpusOptions(const SynthOptions& options,
                          std::vector<const StyleDef*>* styles) {
  if (options.out_dir.empty()) {
    return Status::InvalidArgument("synth: out_dir is empty");
  }
  if (options.count < 1 || options.count > 1000000) {
    return Status::InvalidArgument("synth: count " +
                                   std::to_string(options.count) +
                                   " out of range [1, 1000000]");
  }
  MOTIONDB_RETURN_IF_ERROR(CheckFps(options.fps));
  if (!Finite(options.min_seconds) || !Finite(options.max_seconds) ||
      options.min_seconds <= 0 || options.max_seconds < options.min_seconds ||
      options.max_seconds > 3600) {
    return Status::InvalidArgument(
        "synth: need 0 < min_seconds <= max_seconds <= 3600, got " +
        std::to_string(options.min_seconds) + " and " +
        std::to_string(options.max_seconds));
  }
  if (std::lround(options.min_seconds * options.fps) < 2) {
    return Status::InvalidArgument(
        "synth: min_seconds gives fewer than 2 frames");
  }
  for (const std::string& name :
       options.styles.empty() ? SynthStyles() : options.styles) {
    const StyleDef* def = FindStyle(name);
    if (def == nullptr) return UnknownStyle(name);
    styles->push_back(def);
  }
  return Status::OK();
}

// Writes corpus file i (the n-th of its style) and appends its labels.csv
// row; `text` is scratch space reused between files.
Status WriteCorpusFile(const SynthOptions& options, const fs::path& root,
                       const StyleDef& def, int i, int n, std::string* text,
                       std::string* labels, SynthFile* file) {
  const uint64_t file_seed =
      Mix(options.seed ^ Mix(static_cast<uint64_t>(i) + 1));
  Rng rng(file_seed);
  file->style = def.name;
  file->tempo_hz = Round4(rng.Uniform(def.min_tempo, def.max_tempo));
  file->stride = Round4(def.nominal_stride * rng.Uniform(0.8, 1.2));
  const double seconds = rng.Uniform(options.min_seconds, options.max_seconds);
  file->frames =
      static_cast<int>(std::max(2L, std::lround(seconds * options.fps)));
  char name[64];
  std::snprintf(name, sizeof(name), "synth_%s_%03d", def.name, n);
  file->name = name;
  const fs::path dir = root / def.name;
  const fs::path path = dir / (file->name + ".bvh");
  file->path = path.string();

  MOTIONDB_RETURN_IF_ERROR(MakeDirs(dir.string()));
  MOTIONDB_RETURN_IF_ERROR(GenerateSynthBvh(
      def.name, file->tempo_hz, file->stride, file->frames / options.fps,
      options.fps, file_seed, text));
  MOTIONDB_RETURN_IF_ERROR(WriteFileAtomically(file->path, *text));

  char row[256];
  std::snprintf(row, sizeof(row), "%s/%s.bvh,%s,%s,%.4f,%.4f,%d\n", def.name,
                file->name.c_str(), file->name.c_str(), def.name,
                file->tempo_hz, file->stride, file->frames);
  labels->append(row);
  return Status::OK();
}

// README.txt: that the data is synthetic, how to regenerate it, the format
// and the styles used.
std::string CorpusReadme(const SynthOptions& options,
                         const std::vector<const StyleDef*>& styles) {
  std::string readme =
      "Synthetic motion capture data -- not recorded from people.\n\n"
      "Generated by motiondb synth (MotionDB core/synth/synth.cc, "
      "WriteSynthCorpus) with\n";
  char line[256];
  std::snprintf(line, sizeof(line),
                "  seed %llu, count %d, fps %g, duration %g-%g s, styles: ",
                static_cast<unsigned long long>(options.seed), options.count,
                options.fps, options.min_seconds, options.max_seconds);
  readme += line;
  for (size_t s = 0; s < styles.size(); ++s) {
    readme += (s ? ", " : "") + std::string(styles[s]->name);
  }
  readme += ".\nThe same options give byte-identical files:\n";
  std::snprintf(line, sizeof(line),
                "  motiondb synth --out DIR --count %d --seed %llu --fps %g "
                "--min-seconds %g --max-seconds %g",
                options.count, static_cast<unsigned long long>(options.seed),
                options.fps, options.min_seconds, options.max_seconds);
  readme += line;
  if (!options.styles.empty()) {
    readme += " --styles ";
    for (size_t s = 0; s < styles.size(); ++s) {
      readme += (s ? "," : "") + std::string(styles[s]->name);
    }
  }
  readme +=
      "\n\n"
      "<style>/synth_<style>_NNN.bvh: BVH, CMU cgspeed joint names, Y up,\n"
      "centimetres, floor at y = 0, one simple ~174 cm humanoid.\n"
      "labels.csv: file,name,style,tempo_hz,stride,frames per file.\n"
      "  tempo_hz: cycles per second of the movement (walk/run: gait\n"
      "  cycles, i.e. two steps).\n"
      "  stride: walk/run metres per gait cycle; other styles a\n"
      "  dimensionless amplitude scale (1 = nominal).\n\nStyles:\n";
  for (const StyleDef* s : styles) {
    std::snprintf(line, sizeof(line), "  %-13s %.2f-%.2f Hz  %s\n", s->name,
                  s->min_tempo, s->max_tempo, s->description);
    if (readme.find(line) == std::string::npos) readme += line;
  }
  return readme;
}

}  // namespace

Status WriteSynthCorpus(const SynthOptions& options,
                        std::vector<SynthFile>* files) {
  if (files != nullptr) files->clear();
  std::vector<const StyleDef*> styles;
  MOTIONDB_RETURN_IF_ERROR(CheckCorpusOptions(options, &styles));
  const fs::path root(options.out_dir);
  MOTIONDB_RETURN_IF_ERROR(MakeDirs(root.string()));

  std::string labels = "file,name,style,tempo_hz,stride,frames\n";
  std::vector<int> per_style(kNumStyles, 0);
  std::string text;
  for (int i = 0; i < options.count; ++i) {
    const StyleDef& def = *styles[i % styles.size()];
    const int style_index = static_cast<int>(&def - kStyles);
    const int n = per_style[style_index]++;
    SynthFile file;
    MOTIONDB_RETURN_IF_ERROR(
        WriteCorpusFile(options, root, def, i, n, &text, &labels, &file));
    if (files != nullptr) files->push_back(std::move(file));
  }
  MOTIONDB_RETURN_IF_ERROR(
      WriteFileAtomically((root / "labels.csv").string(), labels));
  return WriteFileAtomically((root / "README.txt").string(),
                             CorpusReadme(options, styles));
}

}  // namespace motiondb
