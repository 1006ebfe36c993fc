#include "core/model/fit.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/model/basis.h"
#include "core/io/motion_io.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

// A motion whose single point follows x(t) given per axis.
Motion SignalMotion(double fps, int frames,
                    double (*fx)(double), double (*fy)(double),
                    double (*fz)(double)) {
  Motion m;
  m.name = "signal";
  m.fps = fps;
  m.point_names = {"p"};
  m.point_parts = {0};
  m.positions.resize(frames, 3);
  for (int f = 0; f < frames; ++f) {
    const double t = f / fps;
    m.positions(f, 0) = fx(t);
    m.positions(f, 1) = fy(t);
    m.positions(f, 2) = fz(t);
  }
  return m;
}

double TwoPi() { return 2 * M_PI; }

// Frequency recovery must hold for the spectral search and for the paper's
// uniform grid / random search alike.
class RecoveryTest : public ::testing::TestWithParam<FrequencySearchKind> {
 protected:
  FitOptions Options(int oscillators, int satellites) const {
    FitOptions o;
    o.oscillators = oscillators;
    o.satellites = satellites;
    o.search = GetParam();
    return o;
  }
};

TEST_P(RecoveryTest, RecoversOneFrequency) {
  Motion m = SignalMotion(
      60, 480,
      [](double t) { return 500 + 80 * std::sin(TwoPi() * 0.8 * t); },
      [](double t) { return 900 + 30 * std::cos(TwoPi() * 0.8 * t + 0.3) +
                            10 * std::sin(TwoPi() * 1.6 * t); },
      [](double t) { return 200 + 50 * std::sin(TwoPi() * 0.8 * t + 1.0); });
  const FitOptions o = Options(1, 12);
  MotionModel model;
  ASSERT_TRUE(FitMotion(m, o, &model).ok());
  ASSERT_EQ(model.segments.size(), 1u);
  ASSERT_EQ(model.segments[0].frequencies_hz.size(), 1u);
  EXPECT_NEAR(model.segments[0].frequencies_hz[0], 0.8, 0.8 * 0.02);
  EXPECT_LT(model.mpjpe_mm, 1.0);
}

TEST_P(RecoveryTest, RecoversTwoFrequencies) {
  // A slow sway at 0.23 Hz and a rhythm at 1.1 Hz, mixed nonlinearly.
  Motion m = SignalMotion(
      60, 900,
      [](double t) {
        return 300 + 120 * std::sin(TwoPi() * 0.23 * t) +
               40 * std::sin(TwoPi() * 1.1 * t);
      },
      [](double t) {
        return 800 + 60 * std::cos(TwoPi() * 1.1 * t) *
                         (1 + 0.5 * std::sin(TwoPi() * 0.23 * t));
      },
      [](double t) { return 100 + 70 * std::cos(TwoPi() * 0.23 * t + 0.4); });
  // 2 x 25 satellites, as in the paper's Table 1. (Much larger networks
  // can explain this signal equally well with other frequency pairs.)
  FitOptions o = Options(2, 25);
  // A uniform grid of step 0.01 Hz holding both planted frequencies: the
  // error basins of this 15 s signal are only ~0.003 Hz wide, so an
  // exhaustive grid finds them only when it (nearly) hits them.
  o.min_hz = 0.15;
  o.max_hz = 1.25;
  o.grid_points = 111;
  MotionModel model;
  ASSERT_TRUE(FitMotion(m, o, &model).ok());
  const std::vector<double>& f = model.segments[0].frequencies_hz;
  ASSERT_EQ(f.size(), 2u);
  EXPECT_LT(f[0], f[1]);  // canonical ascending order
  EXPECT_NEAR(f[0], 0.23, 0.23 * 0.03);
  EXPECT_NEAR(f[1], 1.1, 1.1 * 0.03);
  EXPECT_LT(model.segments[0].relative_error, 2e-3);
}

// The spectral search only: the paper's uniform random search for n = 3
// misses basins 1/(4 duration) wide (bench/fit_bench --search grid).
TEST(FitTest, RecoversThreeFrequencies) {
  // Random search (n > 2), as in the paper, over spectral candidates.
  Motion m = SignalMotion(
      60, 1200,
      [](double t) {
        return 200 * std::sin(TwoPi() * 0.17 * t) +
               60 * std::sin(TwoPi() * 0.9 * t);
      },
      [](double t) { return 500 + 50 * std::cos(TwoPi() * 2.3 * t); },
      [](double t) {
        return 80 * std::sin(TwoPi() * 0.9 * t + 0.5) +
               30 * std::sin(TwoPi() * 2.3 * t + 1.0);
      });
  FitOptions o;
  o.oscillators = 3;
  o.satellites = 27;  // 3 x 3 x 3
  MotionModel model;
  ASSERT_TRUE(FitMotion(m, o, &model).ok());
  const std::vector<double>& f = model.segments[0].frequencies_hz;
  ASSERT_EQ(f.size(), 3u);
  EXPECT_NEAR(f[0], 0.17, 0.17 * 0.03);
  EXPECT_NEAR(f[1], 0.9, 0.9 * 0.03);
  EXPECT_NEAR(f[2], 2.3, 2.3 * 0.03);
}

INSTANTIATE_TEST_SUITE_P(
    Searches, RecoveryTest,
    ::testing::Values(FrequencySearchKind::kSpectral,
                      FrequencySearchKind::kUniformGrid),
    [](const ::testing::TestParamInfo<FrequencySearchKind>& info) {
      return info.param == FrequencySearchKind::kSpectral ? "Spectral"
                                                          : "UniformGrid";
    });

TEST(FitTest, FrequencyTransferIsMeasuredBothWays) {
  MOTIONDB_REQUIRE_DATA();
  Motion m;
  ASSERT_TRUE(ReadMotionFile(testing_util::DataPath(
                                 "cmu_bvh_bvh11_131/131_01.bvh"),
                             ReadOptions(), &m)
                  .ok());
  FitOptions o;
  o.satellites = 36;
  const std::vector<std::string> markers = {"LeftAnkle", "RightAnkle",
                                            "LeftWrist", "RightWrist"};
  std::vector<TransferWay> ways;
  const Status s = CompareFrequencyTransfer(m, o, markers, &ways);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_EQ(ways.size(), 3u);
  EXPECT_EQ(ways[0].search_on, "markers");
  EXPECT_EQ(ways[0].search_points, markers);
  EXPECT_EQ(ways[1].search_on, "others");
  EXPECT_EQ(ways[1].search_points.size(), m.point_names.size() - 4);
  EXPECT_EQ(ways[2].search_on, "all");
  const double named = 4.0 / m.points();
  for (const TransferWay& way : ways) {
    // No sample of this BVH is missing, so the split errors average back
    // to the whole motion's error, weighted by point counts.
    EXPECT_NEAR(way.model.mpjpe_mm,
                named * way.mpjpe_markers_mm +
                    (1 - named) * way.mpjpe_others_mm,
                1e-9)
        << way.search_on;
    EXPECT_LT(way.model.mpjpe_mm, 25.0) << way.search_on;
    EXPECT_GT(way.mpjpe_markers_mm, 0.0);
  }
  // The plain fit with the same markers is the first way.
  FitOptions transfer = o;
  transfer.frequency_markers = markers;
  MotionModel direct;
  ASSERT_TRUE(FitMotion(m, transfer, &direct).ok());
  EXPECT_EQ(direct.segments[0].frequencies_hz,
            ways[0].model.segments[0].frequencies_hz);
  EXPECT_EQ(direct.mpjpe_mm, ways[0].model.mpjpe_mm);

  EXPECT_EQ(CompareFrequencyTransfer(m, o, {"LeftAnkle", "Tail"}, &ways).code(),
            Status::Code::kInvalidArgument);
  EXPECT_EQ(CompareFrequencyTransfer(m, o, m.point_names, &ways).code(),
            Status::Code::kInvalidArgument);
}

TEST(FitTest, RelativeErrorMatchesHandComputation) {
  // Two points, two frames. Point 0: X = (3, 4), fitted (3, 5): axis x has
  // err 1 / norm 25; y and z are exact with norms 1 and 4.
  // eps_0 = sqrt((1/25 + 0 + 0) / 3). Point 1: every axis off by 10%:
  // eps_1 = sqrt(3 * 0.01 / 3) = 0.1.
  Eigen::MatrixXd x(2, 6), fit(2, 6);
  x << 3, 1, 2, 10, 20, 30,
       4, 0, 0, 10, 20, 30;
  fit << 3, 1, 2, 11, 22, 33,
         5, 0, 0, 11, 22, 33;
  const double eps0 = std::sqrt((1.0 / 25) / 3);
  EXPECT_NEAR(RelativeError(x, fit), (eps0 + 0.1) / 2, 1e-15);
  // A missing sample leaves both sums.
  x(1, 0) = std::nan("");
  EXPECT_NEAR(RelativeError(x, fit), (0.0 + 0.1) / 2, 1e-15);
}

TEST(FitTest, ReconstructionReproducesReportedErrors) {
  Motion m = SignalMotion(
      120, 600, [](double t) { return 10 * t + 5 * std::sin(TwoPi() * t); },
      [](double t) { return 1000 + 20 * std::sin(TwoPi() * 2.0 * t); },
      [](double t) { return std::cos(TwoPi() * 0.5 * t) * 100; });
  FitOptions o;
  o.satellites = 25;
  o.cuts = {250};
  MotionModel model;
  ASSERT_TRUE(FitMotion(m, o, &model).ok());
  ASSERT_EQ(model.segments.size(), 2u);
  Eigen::MatrixXd rec;
  ASSERT_TRUE(ReconstructMotion(model, &rec).ok());
  ASSERT_EQ(rec.rows(), 600);
  double dist = 0;
  for (int f = 0; f < 600; ++f)
    dist += (rec.row(f) - m.positions.row(f)).norm();
  EXPECT_DOUBLE_EQ(model.mpjpe_mm, dist / 600);
  // Outside the blend zone a segment alone gives exactly the same numbers.
  const int w = model.blend_frames;
  ASSERT_GT(w, 0);
  Eigen::MatrixXd seg1;
  ASSERT_TRUE(EvaluateSegment(model.segments[1], 120, &seg1).ok());
  EXPECT_TRUE((seg1.bottomRows(350 - w).array() ==
               rec.middleRows(250 + w, 350 - w).array())
                  .all());
  // Reconstructing again from the model alone is bit-for-bit identical.
  Eigen::MatrixXd again;
  ASSERT_TRUE(ReconstructMotion(model, &again).ok());
  EXPECT_TRUE((again.array() == rec.array()).all());
}

TEST(FitTest, SegmentsJoinWithoutAJump) {
  // Small networks fit each segment only roughly, so two segments fitted
  // on their own would disagree at the cut; the blend hides that.
  Motion m = SignalMotion(
      60, 600,
      [](double t) { return 300 * std::sin(TwoPi() * 0.37 * t) * std::cos(0.4 * t); },
      [](double t) { return 100 * std::sin(TwoPi() * 1.3 * t + 0.2 * t * t); },
      [](double t) { return 50 * t + 20 * std::sin(TwoPi() * 2.1 * t); });
  FitOptions o;
  o.oscillators = 1;
  o.satellites = 6;
  o.cuts = {200, 410};
  MotionModel model;
  ASSERT_TRUE(FitMotion(m, o, &model).ok());
  Eigen::MatrixXd rec;
  ASSERT_TRUE(ReconstructMotion(model, &rec).ok());
  double max_step_inside = 0;
  for (int f = 1; f < 600; ++f) {
    if (f == 200 || f == 410) continue;
    max_step_inside = std::max(max_step_inside, (rec.row(f) - rec.row(f - 1)).norm());
  }
  for (int cut : {200, 410}) {
    const double step = (rec.row(cut) - rec.row(cut - 1)).norm();
    EXPECT_LE(step, max_step_inside) << "cut at " << cut;
    // Unblended, the two networks disagree at the cut by much more.
    Eigen::MatrixXd left, right;
    const int i = cut == 200 ? 0 : 1;
    ASSERT_TRUE(EvaluateSegment(model.segments[i], 60, &left).ok());
    ASSERT_TRUE(EvaluateSegment(model.segments[i + 1], 60, &right).ok());
    const double raw = (right.row(0) - left.row(left.rows() - 1)).norm();
    EXPECT_GT(raw, step) << "cut at " << cut;
  }
}

TEST(FitTest, RejectsBadOptionsNamingTheField) {
  Motion m = SignalMotion(
      60, 100, [](double t) { return t; }, [](double t) { return t; },
      [](double t) { return t; });
  MotionModel model;
  FitOptions o;
  o.oscillators = 7;
  Status st = FitMotion(m, o, &model);
  EXPECT_EQ(st.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(st.message().find("oscillators"), std::string::npos);
  o = FitOptions();
  o.cuts = {50, 40};
  st = FitMotion(m, o, &model);
  EXPECT_NE(st.message().find("segments"), std::string::npos);
  o = FitOptions();
  o.frequency_markers = {"nope"};
  st = FitMotion(m, o, &model);
  EXPECT_NE(st.message().find("nope"), std::string::npos);
}

TEST(BasisTest, SatelliteCountsAndConstantColumn) {
  BasisSpec s;
  s.kind = BasisKind::kTorus;
  s.oscillators = 2;
  s.per_axis = 10;
  EXPECT_EQ(s.satellites(), 100);
  s.kind = BasisKind::kPolynomial;
  EXPECT_EQ(s.satellites(), 99);
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(50, 0, 2);
  Eigen::MatrixXd phi;
  for (BasisKind k : {BasisKind::kTorus, BasisKind::kPaperRbf,
                      BasisKind::kHarmonic, BasisKind::kPolynomial}) {
    s.kind = k;
    EvaluateBasis(s, {0.3, 1.2}, t, &phi);
    EXPECT_EQ(phi.cols(), s.satellites() + 1) << BasisKindName(k);
    EXPECT_TRUE((phi.col(0).array() == 1.0).all());
    EXPECT_TRUE(phi.allFinite());
  }
}

TEST(BasisTest, TorusIsGaussianOnOscillatorState) {
  // exp(b (cos(theta - c) - 1)) == exp(-b/2 |u - u_c|^2) with u on the
  // unit circle: the torus basis is an RBF on (sin theta, cos theta).
  BasisSpec s;
  s.kind = BasisKind::kTorus;
  s.oscillators = 1;
  s.per_axis = 4;
  s.sharpness = 3.0;
  Eigen::VectorXd t(1);
  t << 0.37;
  Eigen::MatrixXd phi;
  EvaluateBasis(s, {0.9}, t, &phi);
  const double theta = 2 * M_PI * 0.9 * 0.37;
  for (int j = 0; j < 4; ++j) {
    const double c = 2 * M_PI * j / 4;
    const double d2 = std::pow(std::sin(theta) - std::sin(c), 2) +
                      std::pow(std::cos(theta) - std::cos(c), 2);
    EXPECT_NEAR(phi(0, 1 + j), std::exp(-1.5 * d2), 1e-12);
  }
}

}  // namespace
}  // namespace motiondb
