// Generate: (a) tempo — a generator played at tempo X and refitted should
// show X times its frequencies; (b) switches between shared motions — the
// switching module beside a linear cross-fade and a hard cut: the largest
// per-frame step and the peak joint acceleration inside the switch against
// the two sources' p99.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <Eigen/Core>

#include "bench/bench_flags.h"
#include "bench/bench_util.h"
#include "core/io/motion_io.h"
#include "core/model/generator.h"
#include "core/model/sequence.h"

namespace motiondb {
namespace {

FitOptions g_fit;
FitOptions GeneratorOptions() { return g_fit; }

// The middle 60 % of a take: the steady motion between start and stop.
Motion Steady(const Motion& m) {
  Motion s = m;
  const int a = m.frames() / 5, b = m.frames() - m.frames() / 5;
  s.positions = m.positions.middleRows(a, b - a);
  return s;
}

// CMU ASF bone ends named after the CMU BVH joints at the same place (a
// BVH joint is where its bone starts, an ASF point where its bone ends),
// so a BVH take and an AMC take share points.
const std::map<std::string, std::string>& AsfToBvh() {
  static const std::map<std::string, std::string> names = {
      {"root", "Hips"}, {"lhipjoint", "LeftHip"}, {"lfemur", "LeftKnee"},
      {"ltibia", "LeftAnkle"}, {"lfoot", "LeftToe"}, {"rhipjoint", "RightHip"},
      {"rfemur", "RightKnee"}, {"rtibia", "RightAnkle"}, {"rfoot", "RightToe"},
      {"lowerback", "Chest"}, {"upperback", "Chest2"}, {"thorax", "lowerneck"},
      {"lowerneck", "Neck"}, {"upperneck", "Head"}, {"lclavicle", "LeftShoulder"},
      {"lhumerus", "LeftElbow"}, {"lradius", "LeftWrist"}, {"lwrist", "lhand"},
      {"rclavicle", "RightShoulder"}, {"rhumerus", "RightElbow"}, {"rradius", "RightWrist"},
      {"rwrist", "rhand"}};
  return names;
}

void RenameAsf(Motion* m) {
  for (std::string& n : m->point_names) {
    auto it = AsfToBvh().find(n);
    n = it == AsfToBvh().end() ? "asf:" + n : it->second;
  }
}

std::vector<double> Accelerations(const Eigen::MatrixXd& x, double fps, int a, int b) {
  std::vector<double> acc;
  for (int f = std::max(a, 1); f < std::min<int>(b, x.rows() - 1); ++f)
    for (int k = 0; k < x.cols() / 3; ++k) {
      const Eigen::RowVector3d d = x.block<1, 3>(f + 1, 3 * k) - 2 * x.block<1, 3>(f, 3 * k) +
                                   x.block<1, 3>(f - 1, 3 * k);
      if (d.allFinite()) acc.push_back(d.norm() * fps * fps / 1000.0);  // m/s^2
    }
  return acc;
}

std::vector<double> Steps(const Eigen::MatrixXd& x, int a, int b) {
  std::vector<double> steps;
  for (int f = std::max(a, 1); f < std::min<int>(b, x.rows()); ++f)
    for (int k = 0; k < x.cols() / 3; ++k) {
      const Eigen::RowVector3d d = x.block<1, 3>(f, 3 * k) - x.block<1, 3>(f - 1, 3 * k);
      if (d.allFinite()) steps.push_back(d.norm());
    }
  return steps;
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * (v.size() - 1))];
}

double Max(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); }

bool Load(const std::string& path, Motion* m) {
  Status st = ReadMotionFile(path, ReadOptions(), m);
  if (!st.ok()) std::fprintf(stderr, "%s\n", st.ToString().c_str());
  return st.ok();
}

int TempoTable(const std::vector<Motion>& motions) {
  std::printf("(a) tempo: generator (%d oscillator(s) x %d satellites) played at tempo X for\n"
              "    3 x the recorded duration / X, refitted the same way with the search in\n"
              "    (2/3, 3/2) x X x stored; ratio = refitted / stored.\n\n",
              g_fit.oscillators, g_fit.satellites);
  std::printf("%-8s %6s %-22s %-22s %-18s %9s\n", "motion", "tempo", "stored Hz", "refitted Hz",
              "ratio", "max err");
  for (const Motion& m : motions) {
    GeneratorModel g;
    if (!FitGenerator(m, GeneratorOptions(), &g).ok()) return 1;
    for (double tempo : {0.5, 1.5, 2.0}) {
      SequenceOptions o;
      o.tempo = tempo;
      Motion out = m;
      std::vector<PartSpan> spans;
      // Three times the default length, so the refit's lowest allowed
      // frequency (two cycles over the clip) is well under the expected one.
      const int frames = static_cast<int>(std::lround(3 * m.frames() / tempo));
      if (!PlaySequence({{&g, frames}}, o, &out.positions, &spans).ok())
        return 1;
      // The refit searches (2/3, 3/2) x the expected fundamental: a signal of
      // period T is also 2T-periodic, and a free search slides to the octave.
      FitOptions window = GeneratorOptions();
      window.min_hz = tempo * g.rhythm.frequencies_hz[0] / 1.5;
      window.max_hz = tempo * g.rhythm.frequencies_hz[0] * 1.5;
      GeneratorModel refit;
      if (!FitGenerator(out, window, &refit).ok()) return 1;
      std::string stored, found, ratio;
      double worst = 0.0;
      for (size_t i = 0; i < g.rhythm.frequencies_hz.size(); ++i) {
        const double f0 = g.rhythm.frequencies_hz[i];
        const double f1 = i < refit.rhythm.frequencies_hz.size() ? refit.rhythm.frequencies_hz[i] : 0;
        char buf[64];
        std::snprintf(buf, sizeof(buf), "%s%.4f", i ? " " : "", f0);
        stored += buf;
        std::snprintf(buf, sizeof(buf), "%s%.4f", i ? " " : "", f1);
        found += buf;
        std::snprintf(buf, sizeof(buf), "%s%.4f", i ? " " : "", f1 / f0);
        ratio += buf;
        worst = std::max(worst, std::abs(f1 / f0 / tempo - 1));
      }
      std::printf("%-8s %6.2f %-22s %-22s %-18s %8.2f%%\n", m.name.c_str(), tempo,
                  stored.c_str(), found.c_str(), ratio.c_str(), 100 * worst);
    }
  }
  return 0;
}

struct Method {
  const char* name;
  TransitionKind kind;
  bool align;
  bool glide;
};

int SwitchTable(const Motion& a_in, const Motion& b_in, double transition_s) {
  std::vector<std::vector<std::string>> sets = {a_in.point_names, b_in.point_names};
  const std::vector<std::string> shared = SharedPointNames(sets);
  Motion a, b;
  if (!SelectPoints(a_in, shared, &a).ok() || !SelectPoints(b_in, shared, &b).ok()) return 1;
  GeneratorModel ga, gb;
  if (!FitGenerator(a, GeneratorOptions(), &ga).ok() || !FitGenerator(b, GeneratorOptions(), &gb).ok())
    return 1;
  std::vector<double> rec = Accelerations(a.positions, a.fps, 0, a.frames());
  const std::vector<double> rec_b = Accelerations(b.positions, b.fps, 0, b.frames());
  rec.insert(rec.end(), rec_b.begin(), rec_b.end());
  std::vector<double> steps = Steps(a.positions, 0, a.frames());
  const std::vector<double> steps_b = Steps(b.positions, 0, b.frames());
  steps.insert(steps.end(), steps_b.begin(), steps_b.end());
  // The generators played alone, for their own p99.
  const int part = static_cast<int>(4 * a.fps);
  Eigen::MatrixXd alone_a, alone_b;
  std::vector<PartSpan> spans;
  if (!PlaySequence({{&ga, 2 * part}}, SequenceOptions(), &alone_a, &spans).ok() ||
      !PlaySequence({{&gb, 2 * part}}, SequenceOptions(), &alone_b, &spans).ok())
    return 1;
  std::vector<double> gen = Accelerations(alone_a, a.fps, 0, 2 * part);
  const std::vector<double> gen_b = Accelerations(alone_b, a.fps, 0, 2 * part);
  gen.insert(gen.end(), gen_b.begin(), gen_b.end());
  const double p99_rec = Quantile(rec, 0.99), p99_gen = Quantile(gen, 0.99);
  std::printf("\n%s -> %s, %zu shared points, switch %.2f s: sources' p99 acceleration "
              "%.1f m/s^2 (recorded), %.1f m/s^2 (generators alone); p99 step %.1f mm/frame\n",
              a.name.c_str(), b.name.c_str(), shared.size(), transition_s, p99_rec, p99_gen,
              Quantile(steps, 0.99));
  std::printf("%-28s %14s %16s %14s %12s\n", "method", "max step mm", "peak acc m/s^2",
              "<= p99 rec", "<= p99 gen");
  const Method methods[] = {
      {"switching module", TransitionKind::kSwitching, true, false},
      {"switching + cadence glide", TransitionKind::kSwitching, true, true},
      {"switching, no phase align", TransitionKind::kSwitching, false, false},
      {"linear cross-fade", TransitionKind::kLinearFade, true, false},
      {"linear, no phase align", TransitionKind::kLinearFade, false, false},
      {"hard cut", TransitionKind::kHardCut, true, false}};
  for (const Method& method : methods) {
    SequenceOptions o;
    o.transition = method.kind;
    o.transition_s = transition_s;
    o.align_phase = method.align;
    o.glide_cadence = method.glide;
    Eigen::MatrixXd out;
    if (!PlaySequence({{&ga, part}, {&gb, part}}, o, &out, &spans).ok()) return 1;
    const int s0 = spans[0].switch_start, s1 = spans[0].switch_end;
    const double step = Max(Steps(out, s0, s1 + 1));
    const double peak = Max(Accelerations(out, a.fps, s0, s1 + 1));
    std::printf("%-28s %14.1f %16.1f %14s %12s\n", method.name, step, peak,
                peak <= p99_rec ? "yes" : "no", peak <= p99_gen ? "yes" : "no");
  }
  return 0;
}

}  // namespace
}  // namespace motiondb

int main(int argc, char** argv) {
  using namespace motiondb;
  double transition_s = 1.0;
  CLI::App app("Generate: tempo check and switches between stored motions", "generate_bench");
  bench::ShowDefaults(&app);
  app.add_option("--transition", transition_s, "seconds each switch takes")->check(bench::Above(0));
  g_fit = GenerateFitOptions();
  app.add_option("--oscillators", g_fit.oscillators, "generator oscillators");
  app.add_option("--satellites", g_fit.satellites, "generator satellites");
  const int parsed = bench::ParseBenchFlags(&app, argc, argv);
  if (parsed >= 0) return parsed;
  const std::string data = bench::DataDir();
  Motion walk, walk2, hop, jump;
  if (!Load(data + "/cmu_bvh_bvh11_131/131_01.bvh", &walk) ||
      !Load(data + "/cmu_bvh_bvh11_131/131_02.bvh", &walk2) ||
      !Load(data + "/cmu_bvh_bvh11_131/131_03.bvh", &hop) ||
      !Load(data + "/cmu_asfamc_terryum/16_05.amc", &jump))
    return 1;
  walk = Steady(walk);
  walk2 = Steady(walk2);
  hop = Steady(hop);
  RenameAsf(&jump);
  std::printf("Sources: the middle 60 %% of each take (the steady part); CMU 16_05 (ASF/AMC\n"
              "forward jump) has its bone ends renamed to the CMU BVH joints at the same place.\n\n");
  if (TempoTable({walk, hop}) != 0) return 1;
  std::printf("\n(b) switches: 4 s of A then 4 s of B; the switch spans --transition seconds\n"
              "    around the boundary. Acceleration: |second difference| per joint.\n");
  if (SwitchTable(walk, hop, transition_s) != 0) return 1;
  if (SwitchTable(walk2, jump, transition_s) != 0) return 1;
  return 0;
}
