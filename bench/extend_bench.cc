// Anticipation: each clip's first --observed fraction is given to a
// predictor, which continues it; MPJPE against the recorded frames over the
// next 0.5 s and 1 s. Predictors:
//  - extend: core/model/generator.h (ExtendMotion), the tested method;
//  - hold: the last observed pose;
//  - constant velocity: the last frame-to-frame velocity of every coordinate;
//  - repeat cycle: the last observed cycle repeated, shifted by the
//    centroid's displacement over that cycle;
//  - DMP: a rhythmic DMP per coordinate (bench/rhythmic_dmp.h, least-squares
//    weights) rolled out from the last observed position and velocity, on
//    the coordinates minus the centroid's drift, which is added back.
// The periodic baselines get the generator's cycle (its lowest frequency),
// so they differ from it only in how they continue.
// Usage: extend_bench [--observed F] [--dmp-basis N] [FILE...]; default: the
// CMU 131 clips and every CMU ASF/AMC clip of $MOTIONDB_DATA/catalog.csv.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bench/bench_flags.h"
#include "bench/bench_util.h"
#include "bench/labelled_clips.h"
#include "bench/rhythmic_dmp.h"
#include "core/io/motion_io.h"
#include "core/model/generator.h"

using namespace motiondb;

namespace {

constexpr double kHorizons[2] = {0.5, 1.0};
const char* const kMethods[] = {"extend", "hold", "const velocity", "repeat cycle", "DMP"};
constexpr int kNumMethods = 5;
constexpr int kNumBaselines = kNumMethods - 1;

struct Clip {
  std::string set;
  std::string path;
};

// MPJPE of `predicted` against recorded rows [first, first + rows).
double Mpjpe(const Eigen::MatrixXd& recorded, int first, const Eigen::MatrixXd& predicted,
             int rows) {
  const int points = static_cast<int>(recorded.cols() / 3);
  double sum = 0;
  int n = 0;
  for (int r = 0; r < rows; ++r) {
    for (int k = 0; k < points; ++k) {
      const Eigen::RowVector3d d =
          recorded.block(first + r, 3 * k, 1, 3) - predicted.block(r, 3 * k, 1, 3);
      if (!d.allFinite()) continue;
      sum += d.norm();
      ++n;
    }
  }
  return n > 0 ? sum / n : 0.0;
}

// Mean over points per axis, repeated for every point: frames x 3 points.
Eigen::MatrixXd CentroidPerPoint(const Eigen::MatrixXd& x) {
  const int points = static_cast<int>(x.cols() / 3);
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(x.rows(), 3);
  for (int k = 0; k < points; ++k) c += x.middleCols(3 * k, 3);
  c /= points;
  return c.replicate(1, points);
}

// The baselines' predictions of `rows` frames after the observed x.
Eigen::MatrixXd Hold(const Eigen::MatrixXd& x, int rows) {
  return x.row(x.rows() - 1).replicate(rows, 1);
}

Eigen::MatrixXd ConstantVelocity(const Eigen::MatrixXd& x, int rows) {
  const int n = static_cast<int>(x.rows());
  const Eigen::RowVectorXd v = x.row(n - 1) - x.row(n - 2);
  Eigen::MatrixXd out(rows, x.cols());
  for (int r = 0; r < rows; ++r) out.row(r) = x.row(n - 1) + (r + 1) * v;
  return out;
}

Eigen::MatrixXd RepeatCycle(const Eigen::MatrixXd& x, int period, int rows) {
  const int n = static_cast<int>(x.rows());
  period = std::clamp(period, 1, n - 1);
  const Eigen::MatrixXd c = CentroidPerPoint(x);
  const Eigen::RowVectorXd shift = c.row(n - 1) - c.row(n - 1 - period);
  Eigen::MatrixXd out(rows, x.cols());
  for (int r = 0; r < rows; ++r) {
    const int ahead = r + 1, cycles = (ahead + period - 1) / period;
    out.row(r) = x.row(n - 1 + ahead - cycles * period) + cycles * shift;
  }
  return out;
}

Eigen::MatrixXd DmpRollout(const Eigen::MatrixXd& x, double fps, double period_s,
                           int n_bfs, int rows) {
  const int n = static_cast<int>(x.rows());
  const double dt = 1.0 / fps;
  const int cycle = std::clamp(static_cast<int>(std::lround(period_s * fps)), 1, n - 1);
  const Eigen::MatrixXd c = CentroidPerPoint(x);
  const Eigen::RowVectorXd v = (c.row(n - 1) - c.row(n - 1 - cycle)) / (cycle * dt);
  Eigen::MatrixXd flat = x;
  for (int r = 0; r < n; ++r) flat.row(r) -= v * (r * dt);
  Eigen::MatrixXd out(rows, x.cols());
  for (int col = 0; col < x.cols(); ++col) {
    const Eigen::VectorXd y = flat.col(col);
    const bench::RhythmicDmp dmp = bench::FitRhythmicDmp(y, dt, n_bfs, true, period_s);
    const double yd = bench::Derivative(y, dt)(n - 1);
    const Eigen::VectorXd roll = bench::RollOutDmp(dmp, y(n - 1), yd, (n - 1) * dt, dt, rows + 1);
    for (int r = 0; r < rows; ++r) out(r, col) = roll(r + 1) + v(col) * ((n + r) * dt);
  }
  return out;
}

struct ClipScores {
  // [method][horizon] MPJPE (mm).
  double mpjpe[kNumMethods][2] = {};
  double hz = 0.0;
  double rhythm_weight = 0.0;
  std::string kind;
};

// InvalidArgument when the clip is too short for the split and horizons.
Status ScoreClip(const Motion& m, double observed, int n_bfs, ClipScores* s) {
  const int n_obs = static_cast<int>(std::lround(observed * m.frames()));
  const int rows = static_cast<int>(std::lround(kHorizons[1] * m.fps));
  if (n_obs < 16 || n_obs + rows > m.frames())
    return Status::InvalidArgument(m.name + ": too short for the split");
  Motion given = m;
  given.positions = m.positions.topRows(n_obs);
  Motion extended;
  GeneratorModel model;
  MOTIONDB_RETURN_IF_ERROR(ExtendMotion(given, FitOptions(), kHorizons[1], &extended, &model));
  const double hz = model.rhythm.frequencies_hz.empty() ? 0.0 : model.rhythm.frequencies_hz[0];
  const double period_s = hz > 0 ? 1.0 / hz : n_obs / m.fps;
  s->hz = hz;
  s->kind = GeneratorKindName(model.kind);
  s->rhythm_weight = model.rhythm_weight;
  const Eigen::MatrixXd& x = given.positions;
  const Eigen::MatrixXd preds[kNumMethods] = {
      extended.positions.bottomRows(rows), Hold(x, rows), ConstantVelocity(x, rows),
      RepeatCycle(x, static_cast<int>(std::lround(period_s * m.fps)), rows),
      DmpRollout(x, m.fps, period_s, n_bfs, rows)};
  for (int i = 0; i < kNumMethods; ++i)
    for (int h = 0; h < 2; ++h)
      s->mpjpe[i][h] = Mpjpe(m.positions, n_obs, preds[i],
                             static_cast<int>(std::lround(kHorizons[h] * m.fps)));
  return Status::OK();
}

std::vector<Clip> DefaultClips(const std::string& data) {
  std::vector<Clip> clips;
  for (const char* f : {"131_01", "131_02", "131_03"})
    clips.push_back({"cmu131", data + "/cmu_bvh_bvh11_131/" + f + ".bvh"});
  std::vector<bench::CatalogRow> rows;
  if (bench::ReadCatalog(data, &rows).ok()) {
    for (const bench::CatalogRow& r : rows)
      if (r.source == "cmu_asfamc_terryum" && r.format == "amc")
        clips.push_back({"cmu_asfamc", data + "/" + r.path});
  }
  return clips;
}

void PrintRow(const std::string& name, int clips, const double (&mean)[kNumMethods][2]) {
  std::printf("%-12s %5d", name.c_str(), clips);
  for (int h = 0; h < 2; ++h) {
    double best = 1e300;
    for (int i = 0; i < kNumMethods; ++i) std::printf(" %8.1f", mean[i][h]);
    for (int i = 1; i < kNumMethods; ++i) best = std::min(best, mean[i][h]);
    std::printf(" %6.2fx", mean[0][h] / best);
  }
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  double observed = 0.6;
  int n_bfs = 50;
  bool per_clip = false;
  std::vector<std::string> files;
  CLI::App app("Extend (anticipation) against hold, constant velocity, repeat cycle, DMP",
               "extend_bench");
  bench::ShowDefaults(&app);
  app.add_option("--observed", observed, "fraction of each clip given to the predictors")
      ->check(CLI::Range(0.1, 0.95));
  app.add_option("--dmp-basis", n_bfs, "DMP basis functions per cycle")->check(bench::Above(0));
  app.add_flag("--per-clip", per_clip,
               "print every clip's kind, cycle, rhythm weight and numbers");
  app.add_option("files", files, "motion files (default: CMU 131 and the CMU ASF/AMC set)");
  const int parsed = bench::ParseBenchFlags(&app, argc, argv);
  if (parsed >= 0) return parsed;
  std::vector<Clip> clips;
  for (const std::string& f : files) clips.push_back({"files", f});
  if (clips.empty()) clips = DefaultClips(bench::DataDir());
  std::map<std::string, std::vector<ClipScores>> by_set;
  std::vector<ClipScores> all;
  for (const Clip& c : clips) {
    Motion m;
    Status st = ReadMotionFile(c.path, ReadOptions(), &m);
    ClipScores s;
    if (st.ok()) st = ScoreClip(m, observed, n_bfs, &s);
    if (!st.ok()) {
      std::fprintf(stderr, "skipped: %s\n", st.ToString().c_str());
      continue;
    }
    if (per_clip) {
      std::printf("%-10s %-6s %5.2f Hz w %.2f", m.name.c_str(), s.kind.c_str(), s.hz,
                  s.rhythm_weight);
      for (int h = 0; h < 2; ++h)
        for (int i = 0; i < kNumMethods; ++i) std::printf(" %7.1f", s.mpjpe[i][h]);
      std::printf("\n");
    }
    by_set[c.set].push_back(s);
    all.push_back(s);
  }
  std::printf("First %.0f %% of each clip given; MPJPE (mm) over the next 0.5 s | 1 s;\n"
              "ratio = extend / best baseline (of %d).\n\n",
              100 * observed, kNumBaselines);
  std::printf("%-12s %5s", "set", "clips");
  for (int h = 0; h < 2; ++h) {
    std::printf(" %8s %8s %8s %8s %8s %7s", "extend", "hold", "constvel", "repeat", "DMP",
                "ratio");
  }
  std::printf("\n");
  auto report = [&](const std::string& name, const std::vector<ClipScores>& v) {
    double mean[kNumMethods][2] = {};
    for (const ClipScores& s : v)
      for (int i = 0; i < kNumMethods; ++i)
        for (int h = 0; h < 2; ++h) mean[i][h] += s.mpjpe[i][h] / v.size();
    PrintRow(name, static_cast<int>(v.size()), mean);
  };
  for (const auto& [set, v] : by_set) report(set, v);
  report("overall", all);
  (void)kMethods;
  return 0;
}
