#include "core/model/frequency_search.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <vector>

#include <Eigen/Eigenvalues>

#include "core/model/basis.h"
#include "core/model/least_squares.h"

namespace motiondb {

namespace {

// The search fits at least this many frames (more when the basis is big).
constexpr int kSearchFramesFloor = 240;
// Principal components kept for the search target.
constexpr int kMaxComponents = 24;
// Spectral peaks turned into candidates.
constexpr int kPeaks = 5;
constexpr double kSearchLambda = 1e-6;
// Grid points per oscillator of the network that ranks candidates.
constexpr int kCoarsePerAxis = 6;

// The search target: scaled, subsampled, centred and PCA-reduced
// coordinates. Squared residuals here sum to the paper's squared relative
// errors (eq. 23-25) over all columns, up to the discarded variance.
struct SearchTarget {
  Eigen::MatrixXd y;  // frames x components
  Eigen::VectorXd t;  // seconds from the segment start
  double discarded = 0.0;
  double total = 0.0;  // sum of squared scaled values (denominators)
  int columns = 0;
};

SearchTarget MakeTarget(const Eigen::MatrixXd& x, double fps, int stride) {
  SearchTarget target;
  const int rows = static_cast<int>((x.rows() + stride - 1) / stride);
  std::vector<int> cols;
  std::vector<double> scale;
  for (int c = 0; c < x.cols(); ++c) {
    const double norm = x.col(c).squaredNorm();
    if (norm > 0) {
      cols.push_back(c);
      scale.push_back(1.0 / std::sqrt(norm));
    }
  }
  Eigen::MatrixXd z(rows, cols.size());
  for (int r = 0; r < rows; ++r)
    for (size_t i = 0; i < cols.size(); ++i)
      z(r, i) = x(r * stride, cols[i]) * scale[i];
  target.columns = static_cast<int>(cols.size());
  target.total = z.squaredNorm();
  target.t.resize(rows);
  for (int r = 0; r < rows; ++r) target.t(r) = static_cast<double>(r) * stride / fps;
  Eigen::RowVectorXd mean = z.colwise().mean();
  z.rowwise() -= mean;
  const double centred = z.squaredNorm();
  if (z.cols() <= kMaxComponents) {
    target.y = std::move(z);
    return target;
  }
  Eigen::MatrixXd cov = z.transpose() * z;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  // Eigenvalues ascending: keep the largest until 1e-7 of the variance
  // is left (or kMaxComponents).
  const int c = static_cast<int>(cov.rows());
  int keep = 0;
  double kept = 0.0;
  while (keep < kMaxComponents && keep < c) {
    kept += std::max(0.0, eig.eigenvalues()(c - 1 - keep));
    ++keep;
    if (centred - kept <= 1e-7 * centred) break;
  }
  target.y = z * eig.eigenvectors().rightCols(keep);
  target.discarded = std::max(0.0, centred - target.y.squaredNorm());
  return target;
}

// The search's objective for a frequency vector. A pattern search comes
// back to points it has scored (a step out and the step back), so scores
// are remembered by the exact vector; candidate vectors share frequencies,
// so one oscillator's basis factor is remembered by its frequency.
class Objective {
 public:
  Objective(const SearchTarget& target, const BasisSpec& spec)
      : target_(target), spec_(spec), yy_(target.y.squaredNorm()) {}

  double operator()(const std::vector<double>& freqs) {
    auto seen = scores_.find(freqs);
    if (seen != scores_.end()) return seen->second;
    ++evaluations_;
    std::vector<const Eigen::MatrixXd*> factors, pairs;
    for (double f : freqs) {
      auto it = factors_.find(f);
      if (it == factors_.end()) {
        it = factors_.emplace(f, Factor()).first;
        AxisFactor(spec_, f, target_.t, &it->second.values);
        if (spec_.oscillators == 2 || spec_.oscillators == 3)
          it->second.pairs = FactorPairProducts(it->second.values);
      }
      factors.push_back(&it->second.values);
      pairs.push_back(&it->second.pairs);
    }
    CombineFactors(spec_, factors, &phi_);
    FactorGram(spec_, factors, phi_, &gram_,
               spec_.oscillators == 2 || spec_.oscillators == 3
                   ? pairs
                   : std::vector<const Eigen::MatrixXd*>());
    cross_.noalias() = phi_.transpose() * target_.y;
    const double sse = RidgeResidual(gram_, cross_, yy_, kSearchLambda) + target_.discarded;
    const double score = std::sqrt(sse / std::max(target_.columns, 1));
    scores_.emplace(freqs, score);
    return score;
  }
  int evaluations() const { return evaluations_; }

 private:
  const SearchTarget& target_;
  BasisSpec spec_;
  double yy_;
  Eigen::MatrixXd phi_, gram_, cross_;  // per evaluation, kept to reuse their storage
  int evaluations_ = 0;
  std::map<std::vector<double>, double> scores_;
  struct Factor {
    Eigen::MatrixXd values;  // AxisFactor
    Eigen::MatrixXd pairs;   // FactorPairProducts (two oscillators)
  };
  std::map<double, Factor> factors_;  // one oscillator's, by frequency
};

// target.y detrended (travel and drift would otherwise swamp the low
// frequencies) and Hann-windowed, ready for its spectrum.
Eigen::MatrixXd TaperedTarget(const SearchTarget& target) {
  const int rows = static_cast<int>(target.y.rows());
  Eigen::MatrixXd y = target.y;
  const double tm = target.t.mean();
  const Eigen::VectorXd tc = target.t.array() - tm;
  const double stt = tc.squaredNorm();
  for (int c = 0; c < y.cols(); ++c) {
    const double slope = tc.dot(y.col(c)) / stt;
    y.col(c) -= (slope * tc).eval();
    y.col(c).array() -= y.col(c).mean();
  }
  for (int r = 0; r < rows; ++r)
    y.row(r) *= 0.5 - 0.5 * std::cos(2 * M_PI * r / (rows - 1));
  return y;
}

// cos and sin of 2 pi (lo + j df) t(r), frequencies x rows, for `count`
// frequencies j of the evenly spaced times t (rows >= 2).
struct PhasorTable {
  Eigen::MatrixXd cs, sn;
};

int SpectrumCount(double lo, double hi, double df) {
  return std::min(4000, std::max(2, static_cast<int>((hi - lo) / df) + 1));
}

PhasorTable MakePhasorTable(const Eigen::VectorXd& t, double lo, double df, int count) {
  const int rows = static_cast<int>(t.size());
  // Each frequency's phasor advances by one rotation per row: two trig
  // calls per frequency, not two per sample (relative drift ~rows x
  // 1e-16). Frequencies x rows, so a row's rotation runs over all
  // frequencies at once.
  const double dt = t(1) - t(0);
  Eigen::ArrayXd w(count), c(count), s(count), step_c(count), step_s(count);
  for (int j = 0; j < count; ++j) {
    w(j) = 2 * M_PI * (lo + j * df);
    step_c(j) = std::cos(w(j) * dt);
    step_s(j) = std::sin(w(j) * dt);
    c(j) = std::cos(w(j) * t(0));
    s(j) = std::sin(w(j) * t(0));
  }
  PhasorTable table;
  table.cs.resize(count, rows);
  table.sn.resize(count, rows);
  Eigen::ArrayXd next_c(count);
  for (int r = 0; r < rows; ++r) {
    table.cs.col(r) = c.matrix();
    table.sn.col(r) = s.matrix();
    next_c = c * step_c - s * step_s;
    s = s * step_c + c * step_s;
    c = next_c;
  }
  return table;
}

// The kPeaks strongest local maxima of `power` (grid lo + j df), strongest
// first.
std::vector<double> PeaksOf(const Eigen::VectorXd& power, double lo, double df) {
  const int count = static_cast<int>(power.size());
  std::vector<std::pair<double, double>> peaks;  // (power, hz)
  for (int j = 0; j < count; ++j) {
    const bool left = j == 0 || power(j) >= power(j - 1);
    const bool right = j + 1 == count || power(j) > power(j + 1);
    if (!left || !right) continue;
    double hz = lo + j * df;
    if (j > 0 && j + 1 < count) {
      // Parabolic interpolation of log power: the grid alone is df coarse,
      // and the objective's basins are barely wider than that.
      const double a = std::log(power(j - 1) + 1e-300);
      const double b = std::log(power(j) + 1e-300);
      const double c = std::log(power(j + 1) + 1e-300);
      const double den = a - 2 * b + c;
      if (den < 0) hz += df * std::clamp(0.5 * (a - c) / den, -0.5, 0.5);
    }
    peaks.push_back({power(j), hz});
  }
  std::sort(peaks.rbegin(), peaks.rend());
  std::vector<double> out;
  for (const auto& p : peaks) {
    if (static_cast<int>(out.size()) == kPeaks) break;
    out.push_back(p.second);
  }
  return out;
}

// The pooled power spectrum of the tapered target y on `table`'s grid.
Eigen::VectorXd PooledPower(const PhasorTable& table, const Eigen::MatrixXd& y) {
  const Eigen::MatrixXd a = table.cs * y, b = table.sn * y;
  return (a.array().square() + b.array().square()).rowwise().sum();
}

// Frequencies of the strongest peaks of the pooled power spectrum of
// target.y (detrended, Hann-windowed), on a grid of step df.
std::vector<double> SpectralPeaks(const SearchTarget& target, double lo,
                                  double hi, double df) {
  if (target.y.rows() < 4) return {};
  const Eigen::MatrixXd y = TaperedTarget(target);
  const PhasorTable table = MakePhasorTable(target.t, lo, df, SpectrumCount(lo, hi, df));
  return PeaksOf(PooledPower(table, y), lo, df);
}

struct Candidate {
  std::vector<double> freqs;
  double error = std::numeric_limits<double>::infinity();
};

}  // namespace

int PerAxisFor(int satellites, int oscillators, BasisKind kind) {
  const int extra =
      (kind == BasisKind::kHarmonic || kind == BasisKind::kPolynomial) ? 1 : 0;
  int best = 1;
  double best_gap = std::numeric_limits<double>::infinity();
  for (int m = 1; m <= 1024; ++m) {
    const double count = std::pow(m, oscillators) - extra;
    const double gap = std::fabs(count - satellites);
    if (gap < best_gap) {
      best_gap = gap;
      best = m;
    }
    if (count > satellites) break;
  }
  return best;
}

std::vector<double> SharpnessCandidates(const BasisSpec& spec) {
  const int m = std::max(spec.per_axis, 1);
  std::vector<double> out;
  switch (spec.kind) {
    case BasisKind::kTorus: {
      // von Mises concentration for a bump of angular width s * spacing.
      const double spacing = 2 * M_PI / m;
      for (double s : {0.45, 0.6, 0.8, 1.1})
        out.push_back(1.0 / std::pow(s * spacing, 2));
      break;
    }
    case BasisKind::kPaperRbf: {
      const double spacing = m > 1 ? 2.0 / (m - 1) : 2.0;
      for (double s : {0.45, 0.6, 0.8, 1.1}) out.push_back(1.0 / (s * spacing));
      break;
    }
    case BasisKind::kHarmonic:
      for (double b : {0.5, 1.0, 1.5}) out.push_back(b);
      break;
    case BasisKind::kPolynomial:
      out.push_back(1.0);
      break;
  }
  return out;
}

SearchPlan PlanSearch(const FitOptions& options, int frames, double fps) {
  SearchPlan plan;
  plan.spec.kind = options.basis;
  plan.spec.oscillators = options.oscillators;
  plan.spec.per_axis =
      PerAxisFor(options.satellites, options.oscillators, options.basis);
  const std::vector<double> sharp = SharpnessCandidates(plan.spec);
  plan.spec.sharpness = sharp[sharp.size() / 2];
  const int p = plan.spec.satellites() + 1;
  const int target = std::max(kSearchFramesFloor, 2 * p);
  plan.stride = std::max(1, static_cast<int>(std::lround(static_cast<double>(frames) / target)));
  const double duration = frames / fps;
  plan.lo_hz = options.min_hz > 0 ? options.min_hz : 0.5 / duration;
  // Stay well under the Nyquist rate of the subsampled frames.
  plan.hi_hz = std::min(options.max_hz, fps / plan.stride / 4.0);
  if (plan.hi_hz <= plan.lo_hz) plan.hi_hz = plan.lo_hz * 4;
  return plan;
}

namespace {

// Shrinking pattern search in Hz around `start`: steps df, df/2, ...
// Moves only frequencies from index `first_free` on; with first_free > 0
// the vector is not re-sorted on the way (the objective does not depend
// on the order of the oscillators) and is sorted at the end.
Candidate Refine(Objective& objective, Candidate cur, double df, int rounds,
                 double lo, double hi, int first_free = 0) {
  const int n = static_cast<int>(cur.freqs.size());
  double step = df;
  for (int round = 0; round < rounds; ++round, step /= 2) {
    for (int iter = 0; iter < 6; ++iter) {
      bool improved = false;
      for (int i = first_free; i < n; ++i) {
        for (int dir = -1; dir <= 1; dir += 2) {
          std::vector<double> f = cur.freqs;
          f[i] = std::clamp(f[i] + dir * step, lo, hi);
          if (first_free == 0) std::sort(f.begin(), f.end());
          const double e = objective(f);
          if (e < cur.error) {
            cur.freqs = std::move(f);
            cur.error = e;
            improved = true;
          }
        }
      }
      if (!improved) break;
    }
  }
  std::sort(cur.freqs.begin(), cur.freqs.end());
  return cur;
}

bool ByError(const Candidate& a, const Candidate& b) { return a.error < b.error; }

// Candidate frequencies: spectral peaks, their halves (the basis already
// represents harmonics of an oscillator), and slow clocks; clamped to
// [lo, hi] and at least df / 2 apart.
std::vector<double> CandidateFrequencies(const SearchTarget& target, double lo,
                                         double hi, double df,
                                         double duration) {
  std::vector<double> cand;
  for (double p : SpectralPeaks(target, lo, hi, df)) {
    cand.push_back(p);
    cand.push_back(p / 2);
  }
  for (double c : {0.5, 0.65, 0.8, 0.95}) cand.push_back(c / duration);
  std::sort(cand.begin(), cand.end());
  std::vector<double> uniq;
  for (double c : cand) {
    c = std::clamp(c, lo, hi);
    if (uniq.empty() || c - uniq.back() > df / 2) uniq.push_back(c);
  }
  return uniq;
}

// Starting vectors of n frequencies scored with `rank`, best first: the
// candidates (or, for the uniform grid, `grid` points), extended from
// `known` when given, paired for n = 2 and sampled at random for n > 2.
std::vector<Candidate> StartingPoints(Objective& rank,
                                      const std::vector<double>& uniq,
                                      const std::vector<double>& known, int n,
                                      bool uniform, int grid, double lo,
                                      double hi) {
  std::vector<Candidate> starts;
  auto consider = [&](std::vector<double> f) {
    if (known.empty()) std::sort(f.begin(), f.end());
    Candidate c;
    c.error = rank(f);
    c.freqs = std::move(f);
    starts.push_back(std::move(c));
  };
  const int u = static_cast<int>(uniq.size());
  if (!known.empty()) {
    for (double f : uniq) {
      std::vector<double> v = known;
      v.push_back(f);
      consider(v);
    }
  } else if (uniform && n > 2) {
    // Random search (the paper's choice for n > 2): uniform vectors in Hz.
    std::mt19937_64 rng(0x5eed + n);
    std::uniform_real_distribution<double> in_range(lo, hi);
    for (int s = 0; s < grid * n; ++s) {
      std::vector<double> f(n);
      for (double& v : f) v = in_range(rng);
      consider(f);
    }
  } else if (n == 1) {
    for (double f : uniq) consider({f});
  } else if (n == 2) {
    for (int i = 0; i < u; ++i)
      for (int j = i + 1; j < u; ++j) consider({uniq[i], uniq[j]});
    if (u < 2) consider({lo, hi});
  } else {
    // Random search, as in the paper, over candidate subsets and over
    // log-uniform vectors.
    std::mt19937_64 rng(0x5eed + n);
    std::uniform_int_distribution<int> pick(0, std::max(u - 1, 0));
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int s = 0; s < 30 * n; ++s) {
      std::vector<double> f(n);
      for (double& v : f)
        v = u > 0 && s % 3 != 2 ? uniq[pick(rng)]
                                : lo * std::pow(hi / lo, unit(rng));
      consider(f);
    }
  }
  std::sort(starts.begin(), starts.end(), ByError);
  return starts;
}

// Octave check: a network at f/2 can replay anything one at f does, so
// the search may land on a subharmonic. Prefer the highest frequency
// that explains the data as well (the shortest period), as pitch
// trackers do.
// Octave-checks the first n frequencies.
void PreferHigherOctaves(Objective& full, int n, double hi, Candidate* best) {
  for (int i = 0; i < n; ++i) {
    while (best->freqs[i] * 2 <= hi) {
      std::vector<double> f = best->freqs;
      f[i] *= 2;
      std::sort(f.begin(), f.end());
      const double e = full(f);
      if (!(e <= best->error * 1.05 + 1e-12)) break;
      best->freqs = f;
      best->error = std::min(e, best->error);
    }
  }
}

}  // namespace

SearchOutcome RunFrequencySearch(const Eigen::MatrixXd& coords, double fps,
                                 const FitOptions& options,
                                 const std::vector<double>& known) {
  const int frames = static_cast<int>(coords.rows());
  const SearchPlan plan = PlanSearch(options, frames, fps);
  const SearchTarget target = MakeTarget(coords, fps, plan.stride);
  // Candidates are ranked with a coarse network (a few bumps per
  // oscillator, ~10x cheaper to fit); the winners are refined with the
  // network actually requested.
  BasisSpec coarse_spec = plan.spec;
  coarse_spec.per_axis = std::min(plan.spec.per_axis, kCoarsePerAxis);
  {
    const std::vector<double> sharp = SharpnessCandidates(coarse_spec);
    coarse_spec.sharpness = sharp[sharp.size() / 2];
  }
  Objective coarse(target, coarse_spec);
  Objective full(target, plan.spec);
  const int n = options.oscillators;
  const double lo = plan.lo_hz, hi = plan.hi_hz;
  const double duration = frames / fps;
  const double df = 1.0 / (4.0 * duration);
  std::vector<double> uniq = CandidateFrequencies(target, lo, hi, df, duration);

  // The paper's search scores every grid point with the requested network;
  // the spectral search ranks its (few) candidates with the coarse one.
  const bool uniform = options.search == FrequencySearchKind::kUniformGrid;
  Objective& rank = uniform ? full : coarse;
  // A grid point must fall well inside its basin (~df wide): spacing df/2.
  const int grid =
      options.grid_points > 0
          ? options.grid_points
          : std::clamp(static_cast<int>(std::ceil(2 * (hi - lo) / df)) + 1, 2,
                       400);
  if (uniform) {
    const int g = grid;
    uniq.clear();
    for (int i = 0; i < g; ++i) uniq.push_back(lo + (hi - lo) * i / (g - 1));
  }
  const std::vector<Candidate> starts =
      StartingPoints(rank, uniq, known, n, uniform, grid, lo, hi);

  // Refine the best few coarsely, then judge them with the full network.
  std::vector<Candidate> finalists;
  // An extension starts from frequencies already refined: fewer finalists.
  const int refine = std::min<int>(known.empty() ? 4 : 2, static_cast<int>(starts.size()));
  for (int s = 0; s < refine; ++s) {
    // An extension moves only its new frequency here; all move below.
    Candidate c = Refine(rank, starts[s], df, 2, lo, hi,
                         static_cast<int>(known.size()));
    c.error = full(c.freqs);
    finalists.push_back(std::move(c));
  }
  std::sort(finalists.begin(), finalists.end(), ByError);
  // Grid points start up to a half spacing off the optimum (spectral peaks
  // are interpolated, so one round suffices for them).
  Candidate best =
      Refine(full, finalists.front(), df / 4, uniform ? 4 : 1, lo, hi);
  PreferHigherOctaves(full, n, hi, &best);
  SearchOutcome out;
  out.frequencies_hz = best.freqs;
  out.error = best.error;
  out.evaluations = coarse.evaluations() + full.evaluations();
  return out;
}

double DominantFrequency(const Eigen::MatrixXd& coords, double fps, double lo_hz,
                         double hi_hz, int rows) {
  return DominantFrequencies({&coords}, fps, lo_hz, hi_hz, rows)[0];
}

std::vector<double> DominantFrequencies(const std::vector<const Eigen::MatrixXd*>& coords,
                                        double fps, double lo_hz, double hi_hz, int rows) {
  std::vector<double> out(coords.size(), 0.0);
  if (coords.empty()) return out;
  const int frames = static_cast<int>(coords[0]->rows());
  if (frames < 8 || !(fps > 0)) return out;
  const int stride = std::max(1, static_cast<int>(std::lround(static_cast<double>(frames) / rows)));
  const double hi = std::min(hi_hz, fps / stride / 4.0);
  if (!(hi > lo_hz)) return out;
  const double df = 1.0 / (4.0 * frames / fps);
  // The same frames give every set the same times: one phasor table, and
  // one product with all sets' columns side by side (each column's sums
  // are the same as in a product of its own set).
  std::vector<Eigen::MatrixXd> tapered(coords.size());
  Eigen::VectorXd t;
  int columns = 0;
  for (size_t i = 0; i < coords.size(); ++i) {
    if (coords[i]->cols() == 0) continue;
    const SearchTarget target = MakeTarget(*coords[i], fps, stride);
    if (target.columns == 0 || target.y.rows() < 4) continue;
    tapered[i] = TaperedTarget(target);
    columns += static_cast<int>(tapered[i].cols());
    t = target.t;
  }
  if (columns == 0) return out;
  Eigen::MatrixXd y(t.size(), columns);
  for (size_t i = 0, c = 0; i < coords.size(); c += tapered[i].cols(), ++i)
    y.middleCols(c, tapered[i].cols()) = tapered[i];
  const PhasorTable table = MakePhasorTable(t, lo_hz, df, SpectrumCount(lo_hz, hi, df));
  const Eigen::MatrixXd a = table.cs * y, b = table.sn * y;
  for (size_t i = 0, c = 0; i < coords.size(); c += tapered[i].cols(), ++i) {
    if (tapered[i].cols() == 0) continue;
    const Eigen::Index n = tapered[i].cols();
    const Eigen::VectorXd power = (a.middleCols(c, n).array().square() +
                                   b.middleCols(c, n).array().square()).rowwise().sum();
    const std::vector<double> peaks = PeaksOf(power, lo_hz, df);
    if (!peaks.empty()) out[i] = peaks.front();
  }
  return out;
}

}  // namespace motiondb
