// retrieval_bench's baseline (a) and descriptor dump (retrieval_baselines.h).
#include "bench/retrieval_baselines.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>

#include <Eigen/Core>

#include "core/features/descriptor.h"

namespace motiondb {
namespace bench {

namespace {

// Root (trunk centroid) per frame, frames x 3, ignoring missing samples.
Eigen::MatrixXd Root(const Motion& m) {
  Eigen::MatrixXd root = Eigen::MatrixXd::Zero(m.frames(), 3);
  Eigen::VectorXd n = Eigen::VectorXd::Zero(m.frames());
  bool any_trunk = false;
  for (int k = 0; k < m.points(); ++k)
    any_trunk |= m.point_parts[k] == static_cast<int>(BodyPart::kTrunk);
  for (int k = 0; k < m.points(); ++k) {
    if (any_trunk && m.point_parts[k] != static_cast<int>(BodyPart::kTrunk)) continue;
    for (int r = 0; r < m.frames(); ++r) {
      const Eigen::Vector3d p = m.positions.block<1, 3>(r, 3 * k).transpose();
      if (!p.allFinite()) continue;
      root.row(r) += p.transpose();
      n(r) += 1;
    }
  }
  for (int r = 0; r < m.frames(); ++r)
    if (n(r) > 0) root.row(r) /= n(r);
  return root;
}

}  // namespace

std::vector<double> FftFeatures(const Motion& m) {
  const Eigen::MatrixXd root = Root(m);
  const int n = m.frames() - 1;
  std::vector<double> f(kNumBodyParts, 0.0);
  if (n < 8) return f;
  const int kmax = std::min(n / 2, static_cast<int>(8.0 * n / m.fps));
  const int kmin = std::max(1, static_cast<int>(std::ceil(0.25 * n / m.fps)));
  for (int part = 0; part < kNumBodyParts; ++part) {
    std::vector<double> power(kmax + 1, 0.0);
    bool any = false;
    for (int k = 0; k < m.points(); ++k) {
      if (m.point_parts[k] != part) continue;
      for (int a = 0; a < 3; ++a) {
        Eigen::VectorXd v(n);
        bool ok = true;
        for (int r = 0; r < n; ++r) {
          v(r) = ((m.positions(r + 1, 3 * k + a) - root(r + 1, a)) -
                  (m.positions(r, 3 * k + a) - root(r, a))) * m.fps;
          ok &= std::isfinite(v(r));
        }
        if (!ok) continue;
        any = true;
        v.array() -= v.mean();
        for (int b = kmin; b <= kmax; ++b) {
          std::complex<double> acc = 0;
          const double w = -2 * M_PI * b / n;
          for (int r = 0; r < n; ++r) acc += v(r) * std::polar(1.0, w * r);
          power[b] += std::norm(acc);
        }
      }
    }
    if (!any) continue;
    int best = kmin;
    for (int b = kmin; b <= kmax; ++b)
      if (power[b] > power[best]) best = b;
    f[part] = std::log2(best * m.fps / n);
  }
  return f;
}

Status DumpDescriptors(const std::string& path, const std::vector<Item>& items,
                       const std::vector<StoredMotion>& stored) {
  FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return Status::IOError("cannot write " + path);
  TrajectoryOptions to;
  to.rate_hz = 30;
  to.max_samples = 1 << 20;
  for (size_t i = 0; i < items.size(); ++i) {
    std::fprintf(f, "%s,%s", items[i].name.c_str(), items[i].label.c_str());
    for (float v : stored[i].segment_features[0]) std::fprintf(f, ",%g", v);
    for (double v : FftFeatures(items[i].motion)) std::fprintf(f, ",%g", v);
    PartTrajectories tr;
    const Status st = ComputePartTrajectories(items[i].motion.positions,
                                              items[i].motion.point_parts,
                                              items[i].motion.fps, to, &tr);
    if (!st.ok()) {
      std::fclose(f);
      return st;
    }
    for (int p = 0; p < kNumBodyParts; ++p) {
      double mean[3] = {0, 0, 0}, sq[3] = {0, 0, 0};
      const int m = tr.parts[p].empty() ? 0 : tr.samples;
      for (int r = 0; r < m; ++r)
        for (int c = 0; c < 3; ++c) {
          mean[c] += tr.parts[p][3 * r + c];
          sq[c] += double(tr.parts[p][3 * r + c]) * tr.parts[p][3 * r + c];
        }
      for (int c = 0; c < 3; ++c) {
        const double mu = m ? mean[c] / m : 0;
        const double sd = m ? std::sqrt(std::max(0.0, sq[c] / m - mu * mu)) : 0;
        std::fprintf(f, ",%g,%g", mu, sd);
      }
    }
    std::fprintf(f, "\n");
  }
  std::fclose(f);
  return Status::OK();
}

}  // namespace bench
}  // namespace motiondb
