// The parts of core/model/sequence.h around the playback: settings checks,
// the switch weights from the switching module, frame shares and point
// matching.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <string>

#include "core/model/sequence.h"
#include "core/model/switching.h"

namespace motiondb {

namespace {

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

Status CheckRange(const std::string& name, const std::optional<double>& v, double max,
                  const char* unit) {
  if (!v.has_value()) return Status::OK();
  if (!std::isfinite(*v) || *v <= 0 || *v > max) {
    return Status::InvalidArgument(name + " must be in (0, " + Number(max) + "]" + unit +
                                   " (got " + Number(*v) + ")");
  }
  return Status::OK();
}

// One switch of a two-state module at its own time scale: z from the
// simulation (step kStep) and where the switch starts and ends.
struct SwitchProfile {
  std::vector<double> z;
  double z1 = 0, z2 = 0, eps = 0;
  int begin = 0, end = 0;  // samples where z leaves z1 + eps / reaches z2 - eps
  Status status;
};
constexpr double kStep = 0.002;

// The module (m = 2, beta = 1/2) starts at rest in its first basin; a
// raised-cosine pulse on z (smooth, so z's rate has no step) moves it to the
// second, where it settles. The switch is where z is within the middle
// (1 - 2 eps) of the way between the rest points (its slow settling into
// the second basin is left out).
SwitchProfile SimulateProfile() {
  SwitchProfile p;
  SwitchingModule s;
  p.status = DesignSwitchingModule(2, 0.5, 0.1, 40.0, &s);
  if (!p.status.ok()) return p;
  std::vector<double> stable;
  for (const RestPoint& r : SwitchingRestPoints(s, 0.0, 3.0))
    if (r.stable) stable.push_back(r.z);
  if (stable.size() != 2) {
    p.status = Status::Internal("switching module: expected two stable rest points");
    return p;
  }
  p.z1 = stable[0];
  p.z2 = stable[1];
  p.eps = 0.05 * (p.z2 - p.z1);
  Eigen::VectorXd state(3);
  for (int i = 0; i < 2; ++i)
    state(i) = s.kappa / (1.0 + std::exp(-(s.b[i] * p.z1 - s.h_sat[i])));
  state(2) = p.z1;
  const double pulse_s = 2.0, amplitude = 1.0;
  const int steps = static_cast<int>(60.0 / kStep);
  std::vector<double> input(steps, 0.0);
  for (int k = 0; k * kStep < pulse_s; ++k) {
    const double c = std::sin(M_PI * k * kStep / pulse_s);
    input[k] = amplitude * c * c;
  }
  p.z = SimulateSwitching(s, &state, kStep, steps, input);
  int k = 0;
  while (k < static_cast<int>(p.z.size()) && p.z[k] <= p.z1 + p.eps) ++k;
  p.begin = k;
  while (k < static_cast<int>(p.z.size()) && p.z[k] < p.z2 - p.eps) ++k;
  p.end = k;
  if (p.end >= static_cast<int>(p.z.size()) || p.end <= p.begin)
    p.status = Status::Internal("switching module: the pulse did not switch basins");
  return p;
}

const SwitchProfile& Profile() {
  static const SwitchProfile profile = SimulateProfile();
  return profile;
}

}  // namespace

FitOptions GenerateFitOptions() {
  FitOptions o;
  o.oscillators = 1;
  o.satellites = 24;
  return o;
}

Status ValidateGenerateSettings(const GenerateSettings& settings,
                                const GenerateFieldNames& names) {
  MOTIONDB_RETURN_IF_ERROR(CheckRange(names.tempo, settings.tempo, kMaxTempo, ""));
  MOTIONDB_RETURN_IF_ERROR(
      CheckRange(names.seconds, settings.seconds, kMaxGenerateSeconds, " seconds"));
  return CheckRange(names.transition, settings.transition_s, kMaxTransitionSeconds,
                    " seconds");
}

Status SwitchWeights(TransitionKind kind, int frames, std::vector<double>* weights) {
  if (frames < 1) return Status::InvalidArgument("a switch needs at least one frame");
  weights->assign(frames, 0.0);
  if (kind == TransitionKind::kHardCut) {
    for (int j = frames / 2; j < frames; ++j) (*weights)[j] = 1.0;
    return Status::OK();
  }
  if (kind == TransitionKind::kLinearFade) {
    for (int j = 0; j < frames; ++j) (*weights)[j] = (j + 0.5) / frames;
    return Status::OK();
  }
  const SwitchProfile& p = Profile();
  if (!p.status.ok()) return p.status;
  // The module's time scaled so [begin, end] spans the switch's frames.
  for (int j = 0; j < frames; ++j) {
    const double at = p.begin + (j + 0.5) / frames * (p.end - p.begin);
    const int k = std::min(static_cast<int>(at), static_cast<int>(p.z.size()) - 2);
    const double z = p.z[k] + (at - k) * (p.z[k + 1] - p.z[k]);
    double s = (z - p.z1 - p.eps) / (p.z2 - p.z1 - 2 * p.eps);
    s = std::clamp(s, 0.0, 1.0);
    (*weights)[j] = s * s * (3 - 2 * s);
  }
  // z may overshoot and settle back; the weight never goes back.
  for (int j = 1; j < frames; ++j) (*weights)[j] = std::max((*weights)[j], (*weights)[j - 1]);
  return Status::OK();
}

std::vector<int> ShareFrames(int total, const std::vector<double>& durations) {
  std::vector<int> share(durations.size(), 0);
  if (durations.empty()) return share;
  double sum = 0.0;
  for (double d : durations) sum += d;
  double cumulative = 0.0;
  int given = 0;
  for (size_t i = 0; i < durations.size(); ++i) {
    cumulative += durations[i];
    const int end = i + 1 == durations.size()
                        ? total
                        : static_cast<int>(std::lround(total * cumulative / sum));
    share[i] = std::max(1, end - given);
    given += share[i];
  }
  // Rounding up tiny parts to one frame may overshoot; take it from the largest.
  while (given > total) {
    auto largest = std::max_element(share.begin(), share.end());
    if (*largest <= 1) break;
    --*largest;
    --given;
  }
  return share;
}

std::vector<std::string> SharedPointNames(const std::vector<std::vector<std::string>>& sets) {
  if (sets.empty()) return {};
  std::vector<std::set<std::string>> others;
  for (size_t i = 1; i < sets.size(); ++i) others.emplace_back(sets[i].begin(), sets[i].end());
  std::vector<std::string> shared;
  std::set<std::string> seen;
  for (const std::string& name : sets[0]) {
    bool everywhere = seen.insert(name).second;
    for (const std::set<std::string>& o : others) everywhere = everywhere && o.count(name) > 0;
    if (everywhere) shared.push_back(name);
  }
  return shared;
}

Status SelectPoints(const Motion& motion, const std::vector<std::string>& names, Motion* out) {
  std::vector<int> index;
  for (const std::string& name : names) {
    auto it = std::find(motion.point_names.begin(), motion.point_names.end(), name);
    if (it == motion.point_names.end())
      return Status::InvalidArgument("motion '" + motion.name + "' has no point '" + name + "'");
    index.push_back(static_cast<int>(it - motion.point_names.begin()));
  }
  Motion m;
  m.name = motion.name;
  m.label = motion.label;
  m.source_format = motion.source_format;
  m.source_file = motion.source_file;
  m.fps = motion.fps;
  m.positions.resize(motion.frames(), 3 * static_cast<Eigen::Index>(index.size()));
  for (size_t i = 0; i < index.size(); ++i) {
    m.point_names.push_back(motion.point_names[index[i]]);
    m.point_parts.push_back(index[i] < static_cast<int>(motion.point_parts.size())
                                ? motion.point_parts[index[i]]
                                : -1);
    m.positions.middleCols(3 * i, 3) = motion.positions.middleCols(3 * index[i], 3);
  }
  *out = std::move(m);
  return Status::OK();
}

}  // namespace motiondb
