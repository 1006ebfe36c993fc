#include "core/model/sequence.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace motiondb {
namespace {

constexpr double kFps = 60.0;

// A three-point body (head, two feet; y up) moving along x at `speed` with
// a cycle of `hz`; `hop` makes both feet move together, up and down.
Motion Body(const char* name, double hz, double speed, bool hop, int frames) {
  Motion m;
  m.name = name;
  m.fps = kFps;
  m.point_names = {"head", "lfoot", "rfoot"};
  m.point_parts = {0, 4, 5};
  m.positions.resize(frames, 9);
  for (int f = 0; f < frames; ++f) {
    const double t = f / kFps, w = 2 * M_PI * hz;
    for (int k = 0; k < 3; ++k) {
      const double side = k == 1 ? 1.0 : (k == 2 ? -1.0 : 0.0);
      const double swing = hop ? 80 * std::sin(w * t) : side * 200 * std::sin(w * t);
      const double lift = hop ? 120 * (1 + std::cos(w * t)) : 60 * (1 + std::cos(2 * w * t + side));
      m.positions(f, 3 * k + 0) = speed * t + (k == 0 ? 0.3 * swing : swing);
      m.positions(f, 3 * k + 1) = k == 0 ? 1700 + 0.3 * lift : 80 + lift;
      m.positions(f, 3 * k + 2) = side * 120 + 25 * std::cos(w * t);
    }
  }
  return m;
}

FitOptions Small() {
  FitOptions o;
  o.oscillators = 1;
  o.satellites = 24;
  return o;
}

GeneratorModel Fit(const Motion& m) {
  GeneratorModel g;
  EXPECT_TRUE(FitGenerator(m, Small(), &g).ok());
  return g;
}

// Per point, |second difference| x fps^2 at every interior frame of [a, b).
std::vector<double> Accelerations(const Eigen::MatrixXd& x, int a, int b) {
  std::vector<double> acc;
  for (int f = std::max(a, 1); f < std::min<int>(b, x.rows() - 1); ++f)
    for (int k = 0; k < x.cols() / 3; ++k)
      acc.push_back((x.block<1, 3>(f + 1, 3 * k) - 2 * x.block<1, 3>(f, 3 * k) +
                     x.block<1, 3>(f - 1, 3 * k))
                        .norm() *
                    kFps * kFps);
  return acc;
}

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * (v.size() - 1))];
}

double MaxStep(const Eigen::MatrixXd& x, int a, int b) {
  double step = 0.0;
  for (int f = std::max(a, 1); f < b; ++f)
    for (int k = 0; k < x.cols() / 3; ++k)
      step = std::max(step, (x.block<1, 3>(f, 3 * k) - x.block<1, 3>(f - 1, 3 * k)).norm());
  return step;
}

TEST(SequenceTest, SwitchWeightsRiseSmoothlyOverTheRequestedFrames) {
  for (int frames : {30, 120}) {
    std::vector<double> u;
    const Status st = SwitchWeights(TransitionKind::kSwitching, frames, &u);
    ASSERT_TRUE(st.ok()) << st.ToString();
    ASSERT_EQ(u.size(), static_cast<size_t>(frames));
    EXPECT_LT(u.front(), 0.02);
    EXPECT_GT(u.back(), 0.98);
    for (int j = 1; j < frames; ++j) EXPECT_GE(u[j], u[j - 1]);
    // No step: the largest change per frame is a few times the mean one.
    double biggest = 0.0;
    for (int j = 1; j < frames; ++j) biggest = std::max(biggest, u[j] - u[j - 1]);
    EXPECT_LT(biggest, 4.0 / frames);
  }
  // The module's time is scaled: the same fraction of the switch gives the same weight.
  std::vector<double> a, b;
  ASSERT_TRUE(SwitchWeights(TransitionKind::kSwitching, 40, &a).ok());
  ASSERT_TRUE(SwitchWeights(TransitionKind::kSwitching, 120, &b).ok());
  EXPECT_NEAR(a[20], b[61], 0.03);
  std::vector<double> cut;
  ASSERT_TRUE(SwitchWeights(TransitionKind::kHardCut, 10, &cut).ok());
  EXPECT_EQ(cut[4], 0.0);
  EXPECT_EQ(cut[5], 1.0);
  EXPECT_FALSE(SwitchWeights(TransitionKind::kSwitching, 0, &cut).ok());
}

TEST(SequenceTest, LoopingCarriesTheDrift) {
  const Motion walk = Body("walk", 0.9, 1200, false, 300);
  const GeneratorModel g = Fit(walk);
  Eigen::MatrixXd out;
  std::vector<PartSpan> spans;
  const int frames = 3 * 300;
  ASSERT_TRUE(PlaySequence({{&g, frames}}, SequenceOptions(), &out, &spans).ok());
  ASSERT_EQ(out.rows(), frames);
  ASSERT_EQ(spans.size(), 1u);
  EXPECT_EQ(spans[0].end_frame, frames);
  // The head keeps walking forward at the recorded speed, well past the source.
  const double travelled = out(frames - 1, 0) - out(0, 0);
  EXPECT_NEAR(travelled / ((frames - 1) / kFps), 1200, 30);
  // And its height stays the recorded one.
  EXPECT_NEAR(out(frames - 1, 1), walk.positions(0, 1), 40);
  EXPECT_LT(MaxStep(out, 1, frames), 2 * MaxStep(walk.positions, 1, 300));
}

// Plays `g` (fitted on `walk`) at several tempi and refits the output.
void ExpectTempoScalesTheFrequencies(const GeneratorModel& g, const Motion& walk) {
  ASSERT_EQ(g.rhythm.frequencies_hz.size(), 1u);
  for (double tempo : {0.5, 1.5, 2.0}) {
    SequenceOptions o;
    o.tempo = tempo;
    Motion out = walk;
    std::vector<PartSpan> spans;
    // Three times the default length: the refit's lowest allowed frequency
    // (two cycles over the clip) is then well under the expected one.
    const int frames = static_cast<int>(std::lround(3 * walk.frames() / tempo));
    ASSERT_TRUE(PlaySequence({{&g, frames}}, o, &out.positions, &spans).ok());
    // Searched within (2/3, 3/2) x the expected frequency: a signal of
    // period T is also 2T-periodic, and a free search may take the octave.
    FitOptions window = Small();
    window.min_hz = tempo * g.rhythm.frequencies_hz[0] / 1.5;
    window.max_hz = tempo * g.rhythm.frequencies_hz[0] * 1.5;
    GeneratorModel refit;
    ASSERT_TRUE(FitGenerator(out, window, &refit).ok());
    ASSERT_EQ(refit.rhythm.frequencies_hz.size(), 1u);
    EXPECT_NEAR(refit.rhythm.frequencies_hz[0] / g.rhythm.frequencies_hz[0], tempo,
                0.01 * tempo);
    // The stride keeps its length: the speed scales with the tempo.
    EXPECT_NEAR(refit.drift_mm_per_s(0) / g.drift_mm_per_s(0), tempo, 0.05 * tempo);
  }
}

TEST(SequenceTest, TempoScalesTheFrequencies) {
  const Motion walk = Body("walk", 0.9, 1000, false, 360);
  ExpectTempoScalesTheFrequencies(Fit(walk), walk);
}

TEST(SequenceTest, NonlinearCentersRetimeThroughTheirOrbit) {
  const Motion walk = Body("walk", 0.9, 1000, false, 360);
  FitOptions o = Small();
  o.centers = CenterKind::kPendulum;
  GeneratorModel g;
  ASSERT_TRUE(FitGenerator(walk, o, &g).ok());
  ASSERT_EQ(g.rhythm.basis.centers, CenterKind::kPendulum);
  ExpectTempoScalesTheFrequencies(g, walk);
  // At another tempo the center runs on the orbit of another z, so the same
  // phases give other poses; a harmonic orbit does not depend on the tempo.
  Eigen::MatrixXd phases(40, 1);
  for (int r = 0; r < 40; ++r) phases(r, 0) = r / 40.0;
  const Eigen::VectorXd one = Eigen::VectorXd::Ones(40), two = 2 * one;
  Eigen::MatrixXd at1, at2, h1, h2;
  EvaluateRhythm(g, phases, &at1, &one);
  EvaluateRhythm(g, phases, &at2, &two);
  EXPECT_GT((at1 - at2).cwiseAbs().maxCoeff(), 1.0);
  const GeneratorModel harmonic = Fit(walk);
  EvaluateRhythm(harmonic, phases, &h1, &one);
  EvaluateRhythm(harmonic, phases, &h2, &two);
  EXPECT_EQ((h1 - h2).cwiseAbs().maxCoeff(), 0.0);
}

TEST(SequenceTest, SwitchIsContinuousAndWithinTheSourcesAccelerations) {
  const Motion walk = Body("walk", 0.9, 1200, false, 300);
  const Motion hop = Body("hop", 1.4, 500, true, 300);
  const GeneratorModel a = Fit(walk), b = Fit(hop);
  // The sources as the sequence plays them: each generator alone.
  Eigen::MatrixXd alone_a, alone_b;
  std::vector<PartSpan> alone;
  ASSERT_TRUE(PlaySequence({{&a, 300}}, SequenceOptions(), &alone_a, &alone).ok());
  ASSERT_TRUE(PlaySequence({{&b, 300}}, SequenceOptions(), &alone_b, &alone).ok());
  std::vector<double> sources = Accelerations(alone_a, 0, 300);
  const std::vector<double> hop_acc = Accelerations(alone_b, 0, 300);
  sources.insert(sources.end(), hop_acc.begin(), hop_acc.end());
  const double p99 = Percentile(sources, 0.99);
  const double source_step =
      std::max(MaxStep(walk.positions, 1, 300), MaxStep(hop.positions, 1, 300));
  double cut_step = 0.0;
  for (TransitionKind kind : {TransitionKind::kSwitching, TransitionKind::kHardCut}) {
    SequenceOptions o;
    o.transition = kind;
    o.transition_s = 2.0;
    Eigen::MatrixXd out;
    std::vector<PartSpan> spans;
    ASSERT_TRUE(PlaySequence({{&a, 240}, {&b, 240}}, o, &out, &spans).ok());
    ASSERT_EQ(out.rows(), 480);
    ASSERT_EQ(spans.size(), 2u);
    EXPECT_EQ(spans[0].switch_start, 240 - 60);
    EXPECT_EQ(spans[0].switch_end, 240 + 60);
    EXPECT_EQ(spans[1].first_frame, 240);
    const double step = MaxStep(out, spans[0].switch_start, spans[0].switch_end + 1);
    if (kind == TransitionKind::kHardCut) {
      cut_step = step;
      continue;
    }
    EXPECT_LT(step, 1.5 * source_step);
    const std::vector<double> in_switch =
        Accelerations(out, spans[0].switch_start, spans[0].switch_end);
    EXPECT_LE(*std::max_element(in_switch.begin(), in_switch.end()), p99);
  }
  EXPECT_GT(cut_step, 2 * source_step);
}

TEST(SequenceTest, RejectsBadInput) {
  const Motion walk = Body("walk", 0.9, 1200, false, 300);
  const GeneratorModel g = Fit(walk);
  Eigen::MatrixXd out;
  std::vector<PartSpan> spans;
  SequenceOptions o;
  o.tempo = 0.0;
  EXPECT_TRUE(PlaySequence({{&g, 100}}, o, &out, &spans).code() == Status::Code::kInvalidArgument);
  o.tempo = 4.5;
  EXPECT_TRUE(PlaySequence({{&g, 100}}, o, &out, &spans).code() == Status::Code::kInvalidArgument);
  o = SequenceOptions();
  o.transition_s = 2.0;  // 120 frames, longer than a part
  EXPECT_TRUE(PlaySequence({{&g, 100}, {&g, 100}}, o, &out, &spans).code() == Status::Code::kInvalidArgument);
  EXPECT_TRUE(PlaySequence({{&g, kMaxGenerateFrames + 1}}, SequenceOptions(), &out, &spans)
                  .code() == Status::Code::kInvalidArgument);
  EXPECT_TRUE(PlaySequence({}, SequenceOptions(), &out, &spans).code() == Status::Code::kInvalidArgument);

  GenerateSettings s;
  EXPECT_TRUE(ValidateGenerateSettings(s, GenerateFieldNames()).ok());
  for (double tempo : {0.0, -1.0, 4.01, std::nan("")}) {
    s = GenerateSettings();
    s.tempo = tempo;
    const Status st = ValidateGenerateSettings(s, GenerateFieldNames());
    EXPECT_TRUE(st.code() == Status::Code::kInvalidArgument);
    EXPECT_NE(st.message().find("tempo"), std::string::npos) << st.message();
  }
  s = GenerateSettings();
  s.tempo = 4.0;
  EXPECT_TRUE(ValidateGenerateSettings(s, GenerateFieldNames()).ok());
  for (double seconds : {0.0, -2.0, kMaxGenerateSeconds + 1}) {
    s = GenerateSettings();
    s.seconds = seconds;
    EXPECT_TRUE(ValidateGenerateSettings(s, {"--tempo", "--seconds", "--transition"})
                    .message()
                    .find("--seconds") != std::string::npos);
  }
  s = GenerateSettings();
  s.transition_s = 0.0;
  EXPECT_TRUE(ValidateGenerateSettings(s, GenerateFieldNames()).code() == Status::Code::kInvalidArgument);
}

TEST(SequenceTest, SharesFramesAndMatchesPointsByName) {
  const std::vector<int> shares = ShareFrames(100, {1.0, 3.0});
  EXPECT_EQ(shares, (std::vector<int>{25, 75}));
  const std::vector<int> odd = ShareFrames(10, {1.0, 1.0, 1.0});
  EXPECT_EQ(odd[0] + odd[1] + odd[2], 10);
  EXPECT_EQ(SharedPointNames({{"a", "b", "c"}, {"c", "a"}}), (std::vector<std::string>{"a", "c"}));
  EXPECT_TRUE(SharedPointNames({{"a"}, {"b"}}).empty());
  const Motion walk = Body("walk", 0.9, 1200, false, 10);
  Motion feet;
  ASSERT_TRUE(SelectPoints(walk, {"rfoot", "lfoot"}, &feet).ok());
  ASSERT_EQ(feet.points(), 2);
  EXPECT_EQ(feet.point_names[0], "rfoot");
  EXPECT_EQ(feet.positions(3, 0), walk.positions(3, 6));
  EXPECT_TRUE(SelectPoints(walk, {"hand"}, &feet).code() == Status::Code::kInvalidArgument);
}

}  // namespace
}  // namespace motiondb
