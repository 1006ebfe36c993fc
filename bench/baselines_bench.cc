// Baselines for the centralized network at the same parameter count per
// coordinate, on the same clips and segments:
//  - rhythmic DMP (Ijspeert et al. 2013, Neural Comput. 25:328), the whole
//    segment imitated as one cycle of the canonical system, as pydmps does;
//    weights by locally weighted regression (the paper's method) and, to be
//    fair to DMPs, by global least squares;
//  - truncated DCT-II (the first K coefficients of each coordinate).
// Usage: baselines_bench [--basis-functions N] [FILE...]; default files are
// the CMU 131 clips from $MOTIONDB_DATA. Prints a table of mpjpe_mm.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bench/bench_flags.h"
#include "bench/rhythmic_dmp.h"
#include "core/io/motion_io.h"
#include "core/model/fit.h"

using namespace motiondb;

namespace {

double Mpjpe(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y) {
  double sum = 0;
  const int points = static_cast<int>(x.cols() / 3);
  for (int r = 0; r < x.rows(); ++r)
    for (int k = 0; k < points; ++k)
      sum += (x.block(r, 3 * k, 1, 3) - y.block(r, 3 * k, 1, 3)).norm();
  return sum / (x.rows() * points);
}

// Rhythmic DMP of one coordinate, the whole clip as one cycle; returns the
// rollout from the clip's first sample.
Eigen::VectorXd RhythmicDmp(const Eigen::VectorXd& y, double dt, int n_bfs,
                            bool least_squares) {
  const int n = static_cast<int>(y.size());
  const bench::RhythmicDmp dmp = bench::FitRhythmicDmp(y, dt, n_bfs, least_squares, n * dt);
  return bench::RollOutDmp(dmp, y(0), bench::Derivative(y, dt)(0), 0.0, dt, n);
}

Eigen::MatrixXd TruncatedDct(const Eigen::MatrixXd& x, int k) {
  const int n = static_cast<int>(x.rows());
  k = std::min(k, n);
  Eigen::MatrixXd basis(n, k);
  for (int j = 0; j < k; ++j) {
    const double scale = j == 0 ? std::sqrt(1.0 / n) : std::sqrt(2.0 / n);
    for (int i = 0; i < n; ++i) basis(i, j) = scale * std::cos(M_PI / n * (i + 0.5) * j);
  }
  return basis * (basis.transpose() * x);
}

}  // namespace

int main(int argc, char** argv) {
  int n_bfs = 100;
  std::vector<std::string> files;
  CLI::App app("Network fit against DMP and DCT baselines, whole clips", "baselines_bench");
  bench::ShowDefaults(&app);
  app.add_option("--basis-functions", n_bfs, "basis functions (satellites) per coordinate")
      ->check(bench::Above(0));
  app.add_option("files", files, "motion files (default: CMU 131_01 and 131_03)");
  const int parsed = bench::ParseBenchFlags(&app, argc, argv);
  if (parsed >= 0) return parsed;
  if (files.empty()) {
    const char* env = std::getenv("MOTIONDB_DATA");
    std::string data = env ? env : "../shared/data";
    files = {data + "/cmu_bvh_bvh11_131/131_01.bvh", data + "/cmu_bvh_bvh11_131/131_03.bvh"};
  }
  std::printf("Whole clip as one segment, all joints; %d parameters per coordinate\n"
              "(network: 2 oscillators x %d satellites + constant).\n\n",
              n_bfs + 1, n_bfs);
  std::printf("%-10s %16s %16s %16s %12s %14s\n", "motion", "network torus", "network paper",
              "DMP (LWR)", "DMP (LS)", "DCT-II");
  for (const std::string& f : files) {
    Motion m;
    Status st = ReadMotionFile(f, ReadOptions(), &m);
    if (!st.ok()) {
      std::fprintf(stderr, "%s\n", st.ToString().c_str());
      return 1;
    }
    FitOptions o;
    o.satellites = n_bfs;
    MotionModel torus, paper;
    if (!FitMotion(m, o, &torus).ok()) return 1;
    o.basis = BasisKind::kPaperRbf;
    if (!FitMotion(m, o, &paper).ok()) return 1;
    const double dt = 1.0 / m.fps;
    Eigen::MatrixXd lwr(m.frames(), m.positions.cols()), ls(lwr.rows(), lwr.cols());
    for (int c = 0; c < m.positions.cols(); ++c) {
      lwr.col(c) = RhythmicDmp(m.positions.col(c), dt, n_bfs, false);
      ls.col(c) = RhythmicDmp(m.positions.col(c), dt, n_bfs, true);
    }
    const Eigen::MatrixXd dct = TruncatedDct(m.positions, n_bfs + 1);
    std::printf("%-10s %13.3f mm %13.3f mm %13.3f mm %9.3f mm %11.3f mm\n", m.name.c_str(),
                torus.mpjpe_mm, paper.mpjpe_mm, Mpjpe(m.positions, lwr),
                Mpjpe(m.positions, ls), Mpjpe(m.positions, dct));
  }
  return 0;
}
