#include "core/synth/synth.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

constexpr double kPi = 3.14159265358979323846;

const char* const kJointNames[] = {
    "Hips",     "LHipJoint",     "LeftUpLeg",    "LeftLeg",
    "LeftFoot", "LeftToeBase",   "RHipJoint",    "RightUpLeg",
    "RightLeg", "RightFoot",     "RightToeBase", "LowerBack",
    "Spine",    "Spine1",        "Neck",         "Neck1",
    "Head",     "LeftShoulder",  "LeftArm",      "LeftForeArm",
    "LeftHand", "RightShoulder", "RightArm",     "RightForeArm",
    "RightHand"};
constexpr int kNumJoints = sizeof(kJointNames) / sizeof(kJointNames[0]);

std::string Generate(const std::string& style, double tempo, double stride,
                     double seconds, uint64_t seed, double fps = 60) {
  std::string text;
  Status st = GenerateSynthBvh(style, tempo, stride, seconds, fps, seed, &text);
  EXPECT_TRUE(st.ok()) << st.ToString();
  return text;
}

Motion Parse(const std::string& text, const std::string& name) {
  Motion m;
  Status st = ParseMotion(text, name + ".bvh", ReadOptions(), &m);
  EXPECT_TRUE(st.ok()) << st.ToString();
  return m;
}

int Point(const Motion& m, const std::string& name) {
  for (int i = 0; i < m.points(); ++i) {
    if (m.point_names[i] == name) return i;
  }
  ADD_FAILURE() << "no point " << name;
  return 0;
}

// Column of one coordinate (0 x, 1 y up, 2 z) of a point, mm.
Eigen::VectorXd Coord(const Motion& m, const std::string& name, int axis) {
  return m.positions.col(3 * Point(m, name) + axis);
}

double StdDev(const Eigen::VectorXd& v) {
  return std::sqrt((v.array() - v.mean()).square().mean());
}

// Body size in mm whatever the pose: the length of the joint chain from
// the left toe up the leg and spine to the head joint, in frame 0.
double ChainLength(const Motion& m) {
  const char* chain[] = {"LeftToeBase", "LeftFoot", "LeftLeg", "LeftUpLeg",
                         "Hips",        "Spine",    "Spine1",  "Neck",
                         "Neck1",       "Head"};
  double sum = 0;
  for (size_t i = 1; i < sizeof(chain) / sizeof(chain[0]); ++i) {
    const int a = Point(m, chain[i - 1]), b = Point(m, chain[i]);
    sum +=
        (m.positions.block<1, 3>(0, 3 * a) - m.positions.block<1, 3>(0, 3 * b))
            .norm();
  }
  return sum;
}

// Standard deviation of a point's 3-D position around its mean, mm.
double Spread(const Motion& m, const std::string& name) {
  double var = 0;
  for (int axis = 0; axis < 3; ++axis) {
    var += std::pow(StdDev(Coord(m, name, axis)), 2);
  }
  return std::sqrt(var);
}

// Where in [lo, hi] Hz the spectrum of the mean-removed, Hann-windowed
// signal peaks (a plain DFT evaluated on a fine grid).
double DominantFrequency(const Eigen::VectorXd& x, double fps, double lo,
                         double hi) {
  const int n = static_cast<int>(x.size());
  const double mean = x.mean();
  double best_f = lo, best = -1;
  for (double f = lo; f <= hi; f += 0.002) {
    std::complex<double> sum = 0;
    for (int i = 0; i < n; ++i) {
      const double w = 0.5 - 0.5 * std::cos(2 * kPi * i / (n - 1));
      sum += w * (x[i] - mean) * std::polar(1.0, -2 * kPi * f * i / fps);
    }
    if (std::abs(sum) > best) {
      best = std::abs(sum);
      best_f = f;
    }
  }
  return best_f;
}

// The frame rows of a BVH text, split into numbers.
std::vector<std::vector<std::string>> MotionRows(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line) && line.rfind("Frame Time:", 0) != 0) {
  }
  std::vector<std::vector<std::string>> rows;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::vector<std::string> row;
    std::string v;
    while (fields >> v) row.push_back(v);
    rows.push_back(row);
  }
  return rows;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

double MidTempo(const std::string& style) {
  SynthStyleInfo info;
  EXPECT_TRUE(GetSynthStyleInfo(style, &info).ok());
  return 0.5 * (info.min_tempo_hz + info.max_tempo_hz);
}

double NominalStride(const std::string& style) {
  SynthStyleInfo info;
  EXPECT_TRUE(GetSynthStyleInfo(style, &info).ok());
  return info.nominal_stride;
}

TEST(SynthTest, StylesAreListedWithRanges) {
  const std::vector<std::string>& styles = SynthStyles();
  ASSERT_GE(styles.size(), 6u);
  for (const char* want : {"walk", "run", "jump", "wave"}) {
    EXPECT_NE(std::find(styles.begin(), styles.end(), want), styles.end())
        << want;
  }
  std::set<std::string> unique(styles.begin(), styles.end());
  EXPECT_EQ(unique.size(), styles.size());
  for (const std::string& s : styles) {
    SynthStyleInfo info;
    ASSERT_TRUE(GetSynthStyleInfo(s, &info).ok()) << s;
    EXPECT_EQ(info.name, s);
    EXPECT_GT(info.min_tempo_hz, 0) << s;
    EXPECT_LT(info.min_tempo_hz, info.max_tempo_hz) << s;
    EXPECT_LE(info.min_stride, 0.8 * info.nominal_stride) << s;
    EXPECT_GE(info.max_stride, 1.2 * info.nominal_stride) << s;
    EXPECT_FALSE(info.description.empty()) << s;
  }
  SynthStyleInfo walk;
  ASSERT_TRUE(GetSynthStyleInfo("walk", &walk).ok());
  EXPECT_TRUE(walk.stride_is_metres);
  EXPECT_NEAR(walk.min_tempo_hz, 0.8, 1e-9);
  EXPECT_NEAR(walk.max_tempo_hz, 1.2, 1e-9);
  SynthStyleInfo info;
  Status st = GetSynthStyleInfo("moonwalk", &info);
  EXPECT_EQ(st.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(st.message().find("walk"), std::string::npos) << st.message();
}

TEST(SynthTest, SameSeedSameTextOtherSeedDiffers) {
  for (const std::string& style : SynthStyles()) {
    const double tempo = MidTempo(style), stride = NominalStride(style);
    const std::string a = Generate(style, tempo, stride, 3, 7);
    const std::string b = Generate(style, tempo, stride, 3, 7);
    const std::string c = Generate(style, tempo, stride, 3, 8);
    EXPECT_EQ(a, b) << style;
    EXPECT_NE(a, c) << style;
  }
}

TEST(SynthTest, RejectsBadArguments) {
  std::string text;
  auto code = [&](const std::string& style, double tempo, double stride,
                  double seconds, double fps) {
    return GenerateSynthBvh(style, tempo, stride, seconds, fps, 1, &text)
        .code();
  };
  const auto kBad = Status::Code::kInvalidArgument;
  EXPECT_EQ(code("moonwalk", 1, 1, 4, 60), kBad);
  EXPECT_EQ(code("walk", 0, 1.35, 4, 60), kBad);
  EXPECT_EQ(code("walk", -1, 1.35, 4, 60), kBad);
  EXPECT_EQ(code("walk", std::nan(""), 1.35, 4, 60), kBad);
  EXPECT_EQ(code("walk", 1, 0, 4, 60), kBad);
  EXPECT_EQ(code("walk", 1, 50, 4, 60), kBad);
  EXPECT_EQ(code("wave", 2, -1, 4, 60), kBad);
  EXPECT_EQ(code("walk", 1, 1.35, 0, 60), kBad);
  EXPECT_EQ(code("walk", 1, 1.35, 0.01, 60), kBad);  // < 2 frames
  EXPECT_EQ(code("walk", 1, 1.35, 4, 0), kBad);
  EXPECT_EQ(code("walk", 1, 1.35, 4, 1e6), kBad);
  EXPECT_EQ(GenerateSynthBvh("walk", 1, 1.35, 4, 60, 1, nullptr).code(), kBad);
  EXPECT_EQ(code("walk", 1, 1.35, 4, 60), Status::Code::kOk);
}

TEST(SynthTest, TextIsValidBvhWithFourDecimals) {
  const std::string text = Generate("walk", 1.0, 1.35, 2, 3);
  ASSERT_EQ(text.rfind("HIERARCHY\nROOT Hips\n", 0), 0u);
  EXPECT_NE(text.find("CHANNELS 6 Xposition Yposition Zposition Zrotation "
                      "Yrotation Xrotation"),
            std::string::npos);
  EXPECT_NE(text.find("\nMOTION\nFrames: 120\nFrame Time: 0.01666667\n"),
            std::string::npos);
  for (const char* name : kJointNames) {
    EXPECT_NE(text.find(std::string(" ") + name + "\n"), std::string::npos)
        << name;
  }
  size_t end_sites = 0;
  for (size_t at = text.find("End Site"); at != std::string::npos;
       at = text.find("End Site", at + 1)) {
    ++end_sites;
  }
  EXPECT_EQ(end_sites, 5u);  // toes, head, hands
  const auto rows = MotionRows(text);
  ASSERT_EQ(rows.size(), 120u);
  for (const auto& row : rows) {
    ASSERT_EQ(row.size(), static_cast<size_t>(6 + 3 * (kNumJoints - 1)));
    for (const std::string& v : row) {
      const size_t dot = v.find('.');
      ASSERT_NE(dot, std::string::npos) << v;
      EXPECT_EQ(v.size() - dot - 1, 4u) << v;
      EXPECT_NE(v, "-0.0000");
    }
  }
}

// Every style: parses with the expected shape, a ~1.6-1.9 m person, feet on
// (not through) the floor, no jumps between frames.
TEST(SynthTest, EveryStyleParsesToAPlausibleMotion) {
  for (const std::string& style : SynthStyles()) {
    SCOPED_TRACE(style);
    const std::string text =
        Generate(style, MidTempo(style), NominalStride(style), 5, 11);
    const Motion m = Parse(text, "synth_" + style);
    ASSERT_EQ(m.frames(), 300);
    EXPECT_NEAR(m.fps, 60, 1e-6);
    ASSERT_EQ(m.points(), kNumJoints);
    for (int i = 0; i < kNumJoints; ++i) {
      EXPECT_EQ(m.point_names[i], kJointNames[i]);
    }
    ASSERT_TRUE(m.positions.allFinite());
    for (int i = 0; i < m.points(); ++i) {
      EXPECT_GE(m.point_parts[i], 0) << m.point_names[i];
    }

    // Read as centimetres: a ~1.7 m skeleton (toe to head joint).
    EXPECT_GE(ChainLength(m), 1500);
    EXPECT_LE(ChainLength(m), 2000);
    std::vector<double> lowest(m.frames());
    double min_y = 1e9;
    for (int f = 0; f < m.frames(); ++f) {
      lowest[f] = 1e9;
      for (int p = 0; p < m.points(); ++p) {
        lowest[f] = std::min(lowest[f], m.positions(f, 3 * p + 1));
      }
      min_y = std::min(min_y, lowest[f]);
    }
    EXPECT_GE(min_y, -20) << "a joint goes through the floor";
    std::nth_element(lowest.begin(), lowest.begin() + lowest.size() / 2,
                     lowest.end());
    EXPECT_LE(lowest[lowest.size() / 2], 40) << "feet mostly off the floor";

    // Smooth: no point moves faster than 15 m/s, no channel jumps.
    double fastest = 0;
    for (int f = 1; f < m.frames(); ++f) {
      for (int p = 0; p < m.points(); ++p) {
        const Eigen::Vector3d d =
            m.positions.block<1, 3>(f, 3 * p).transpose() -
            m.positions.block<1, 3>(f - 1, 3 * p).transpose();
        fastest = std::max(fastest, d.norm() * m.fps / 1000);
      }
    }
    EXPECT_LT(fastest, 15.0) << "m/s";
    const auto rows = MotionRows(text);
    double max_step_deg = 0, max_step_cm = 0;
    for (size_t f = 1; f < rows.size(); ++f) {
      for (size_t c = 0; c < rows[f].size(); ++c) {
        const double step =
            std::fabs(std::stod(rows[f][c]) - std::stod(rows[f - 1][c]));
        (c < 3 ? max_step_cm : max_step_deg) =
            std::max(c < 3 ? max_step_cm : max_step_deg, step);
      }
    }
    EXPECT_LT(max_step_deg, 25.0);  // 1500 deg/s at 60 fps
    EXPECT_LT(max_step_cm, 10.0);
  }
}

TEST(SynthTest, WaveMovesOneHandButNotTheFeet) {
  for (uint64_t seed : {1, 2, 3, 4}) {
    const Motion m = Parse(Generate("wave", 2.0, 1.0, 6, seed), "wave");
    const double feet =
        std::max(Spread(m, "LeftToeBase"), Spread(m, "RightToeBase"));
    const double left = Spread(m, "LeftHand"), right = Spread(m, "RightHand");
    EXPECT_LT(feet, 10) << "mm, seed " << seed;
    EXPECT_GT(std::max(left, right), 80) << "mm, seed " << seed;
    EXPECT_LT(std::min(left, right), 30) << "mm, seed " << seed;
    // Standing straight: the head joint ~1.6 m above the floor.
    EXPECT_GT(Coord(m, "Head", 1).minCoeff(), 1500) << "seed " << seed;
    EXPECT_LT(Coord(m, "Head", 1).maxCoeff(), 1700) << "seed " << seed;
    // The waving hand is above the head.
    const std::string hand = left > right ? "LeftHand" : "RightHand";
    EXPECT_GT(Coord(m, hand, 1).mean(), Coord(m, "Head", 1).mean());
  }
}

// Horizontal distance between the first and last root positions, mm.
double Travel(const Motion& m) {
  const Eigen::VectorXd x = Coord(m, "Hips", 0), z = Coord(m, "Hips", 2);
  return std::hypot(x[m.frames() - 1] - x[0], z[m.frames() - 1] - z[0]);
}

// Median horizontal speed (mm/s) of a point over the frames where it is
// within `height_mm` of the floor.
double MedianSpeedNearFloor(const Motion& m, const std::string& name,
                            double height_mm) {
  const int p = Point(m, name);
  std::vector<double> speeds;
  for (int f = 1; f < m.frames(); ++f) {
    if (m.positions(f, 3 * p + 1) > height_mm) continue;
    speeds.push_back(
        std::hypot(m.positions(f, 3 * p) - m.positions(f - 1, 3 * p),
                   m.positions(f, 3 * p + 2) - m.positions(f - 1, 3 * p + 2)) *
        m.fps);
  }
  if (speeds.empty()) return 0;
  std::nth_element(speeds.begin(), speeds.begin() + speeds.size() / 2,
                   speeds.end());
  return speeds[speeds.size() / 2];
}

TEST(SynthTest, WalkAndRunAdvanceAtStrideTimesTempoWithoutSkating) {
  struct Case {
    const char* style;
    double tempo, stride;
  };
  for (const Case& c :
       {Case{"walk", 0.8, 1.1}, Case{"walk", 1.0, 1.35}, Case{"walk", 1.2, 1.6},
        Case{"run", 1.3, 2.0}, Case{"run", 1.8, 3.0}}) {
    SCOPED_TRACE(std::string(c.style) + " " + std::to_string(c.tempo));
    const double seconds = 6;
    const Motion m =
        Parse(Generate(c.style, c.tempo, c.stride, seconds, 5), c.style);
    const double expected =
        c.stride * 1000 * c.tempo * (m.frames() - 1) / m.fps;
    EXPECT_NEAR(Travel(m), expected, 0.05 * expected);
    // A foot on the floor stays put.
    EXPECT_LT(MedianSpeedNearFloor(m, "LeftToeBase", 15), 50);
    EXPECT_LT(MedianSpeedNearFloor(m, "RightToeBase", 15), 50);
  }
  const Motion walk = Parse(Generate("walk", 1.0, 1.35, 4, 1), "walk");
  const Motion run = Parse(Generate("run", 1.5, 2.5, 4, 1), "run");
  EXPECT_GT(Travel(run), 2 * Travel(walk));
  // In place styles stay in place.
  for (const char* style :
       {"jump", "wave", "squat", "kick", "punch", "jumping_jack"}) {
    const Motion m = Parse(Generate(style, MidTempo(style), 1.0, 6, 2), style);
    EXPECT_LT(Travel(m), 200) << style;
  }
}

TEST(SynthTest, FootHeightFrequencyMatchesTempo) {
  for (const char* style : {"walk", "run", "jump"}) {
    SynthStyleInfo info;
    ASSERT_TRUE(GetSynthStyleInfo(style, &info).ok());
    for (double tempo :
         {info.min_tempo_hz, MidTempo(style), info.max_tempo_hz}) {
      for (uint64_t seed : {1, 2}) {
        const Motion m =
            Parse(Generate(style, tempo, info.nominal_stride, 8, seed), style);
        for (const char* foot : {"LeftFoot", "RightFoot"}) {
          const double f = DominantFrequency(Coord(m, foot, 1), m.fps, 0.2, 5);
          EXPECT_NEAR(f, tempo, 0.1 * tempo)
              << style << " " << foot << " seed " << seed;
        }
      }
    }
  }
}

TEST(SynthTest, StylesHaveTheirOwnSignatures) {
  // Squat: the root goes down and up a lot, the feet stay.
  {
    const Motion m = Parse(Generate("squat", 0.4, 1.0, 6, 3), "squat");
    const Eigen::VectorXd hips = Coord(m, "Hips", 1);
    EXPECT_GT(hips.maxCoeff() - hips.minCoeff(), 300);
    EXPECT_LT(Spread(m, "LeftToeBase"), 30);
    EXPECT_LT(Spread(m, "RightToeBase"), 30);
  }
  // Kick: one foot rises above hip height, the other stays down.
  for (uint64_t seed : {1, 2, 3}) {
    const Motion m = Parse(Generate("kick", 0.6, 1.0, 6, seed), "kick");
    const Eigen::VectorXd l = Coord(m, "LeftFoot", 1),
                          r = Coord(m, "RightFoot", 1);
    const double high = std::max(l.maxCoeff(), r.maxCoeff());
    const double low = std::min(l.maxCoeff(), r.maxCoeff());
    EXPECT_GT(high, 600) << "seed " << seed;
    EXPECT_LT(low, 120) << "seed " << seed;
  }
  // Jump: both feet leave the floor together.
  {
    const Motion m = Parse(Generate("jump", 0.7, 1.0, 6, 4), "jump");
    const Eigen::VectorXd l = Coord(m, "LeftToeBase", 1),
                          r = Coord(m, "RightToeBase", 1);
    EXPECT_GT(l.cwiseMin(r).maxCoeff(), 80);
  }
  // Run: flight phases with both feet off the floor; walk: never.
  {
    const Motion run = Parse(Generate("run", 1.5, 2.5, 6, 4), "run");
    const Motion walk = Parse(Generate("walk", 1.0, 1.35, 6, 4), "walk");
    auto flight = [](const Motion& m) {
      const Eigen::VectorXd heel_l =
          (Coord(m, "LeftFoot", 1).array() - 70).matrix();
      const Eigen::VectorXd heel_r =
          (Coord(m, "RightFoot", 1).array() - 70).matrix();
      const Eigen::VectorXd low = Coord(m, "LeftToeBase", 1)
                                      .cwiseMin(Coord(m, "RightToeBase", 1))
                                      .cwiseMin(heel_l)
                                      .cwiseMin(heel_r);
      return (low.array() > 20).count();
    };
    EXPECT_GT(flight(run), 20);
    EXPECT_EQ(flight(walk), 0);
  }
  // Jumping jack: both hands go above the head.
  {
    const Motion m = Parse(Generate("jumping_jack", 1.0, 1.0, 6, 4), "jj");
    const Eigen::VectorXd head = Coord(m, "Head", 1);
    const Eigen::VectorXd above =
        (Coord(m, "LeftHand", 1) - head)
            .cwiseMin(Coord(m, "RightHand", 1) - head);
    EXPECT_GT(above.maxCoeff(), 100);
  }
  // Punch: each hand reaches out to an extended arm and back to a guard.
  {
    const Motion m = Parse(Generate("punch", 0.9, 1.0, 6, 4), "punch");
    for (const char* side : {"Left", "Right"}) {
      const int hand = Point(m, std::string(side) + "Hand");
      const int shoulder = Point(m, std::string(side) + "Arm");
      double reach_min = 1e9, reach_max = 0;
      for (int f = 0; f < m.frames(); ++f) {
        const double d = (m.positions.block<1, 3>(f, 3 * hand) -
                          m.positions.block<1, 3>(f, 3 * shoulder))
                             .norm();
        reach_min = std::min(reach_min, d);
        reach_max = std::max(reach_max, d);
      }
      EXPECT_GT(reach_max, 500) << side;
      EXPECT_LT(reach_min, 350) << side;
    }
  }
}

TEST(SynthTest, CorpusWritesFilesLabelsAndReadme) {
  const std::string dir = testing_util::MakeTempDir("synth-corpus");
  SynthOptions options;
  options.out_dir = dir + "/corpus";  // created
  options.count = 10;
  options.seed = 42;
  std::vector<SynthFile> files;
  Status st = WriteSynthCorpus(options, &files);
  ASSERT_TRUE(st.ok()) << st.ToString();
  ASSERT_EQ(files.size(), 10u);
  const std::vector<std::string>& styles = SynthStyles();
  std::set<std::string> names;
  for (size_t i = 0; i < files.size(); ++i) {
    const SynthFile& f = files[i];
    SCOPED_TRACE(f.path);
    EXPECT_EQ(f.style, styles[i % styles.size()]);
    char want[64];
    std::snprintf(want, sizeof(want), "synth_%s_%03d", f.style.c_str(),
                  static_cast<int>(i / styles.size()));
    EXPECT_EQ(f.name, want);
    EXPECT_EQ(f.path, options.out_dir + "/" + f.style + "/" + f.name + ".bvh");
    names.insert(f.name);
    SynthStyleInfo info;
    ASSERT_TRUE(GetSynthStyleInfo(f.style, &info).ok());
    EXPECT_GE(f.tempo_hz, info.min_tempo_hz);
    EXPECT_LE(f.tempo_hz, info.max_tempo_hz);
    EXPECT_GE(f.stride, 0.8 * info.nominal_stride - 1e-9);
    EXPECT_LE(f.stride, 1.2 * info.nominal_stride + 1e-9);
    EXPECT_GE(f.frames, 4 * 60);
    EXPECT_LE(f.frames, 8 * 60);

    Motion m;
    st = ReadMotionFile(f.path, ReadOptions(), &m);
    ASSERT_TRUE(st.ok()) << st.ToString();
    EXPECT_EQ(m.name, f.name);
    EXPECT_EQ(m.frames(), f.frames);
    EXPECT_NEAR(m.fps, 60, 1e-6);
    EXPECT_EQ(m.points(), kNumJoints);
    EXPECT_TRUE(m.positions.allFinite());
    EXPECT_GE(ChainLength(m), 1500);
    EXPECT_LE(ChainLength(m), 2000);
  }
  EXPECT_EQ(names.size(), files.size());

  // labels.csv: header plus one row per file, matching `files`.
  std::istringstream labels(ReadAll(options.out_dir + "/labels.csv"));
  std::string line;
  ASSERT_TRUE(std::getline(labels, line));
  EXPECT_EQ(line, "file,name,style,tempo_hz,stride,frames");
  for (const SynthFile& f : files) {
    ASSERT_TRUE(std::getline(labels, line));
    char want[256];
    std::snprintf(want, sizeof(want), "%s/%s.bvh,%s,%s,%.4f,%.4f,%d",
                  f.style.c_str(), f.name.c_str(), f.name.c_str(),
                  f.style.c_str(), f.tempo_hz, f.stride, f.frames);
    EXPECT_EQ(line, want);
  }
  EXPECT_FALSE(std::getline(labels, line));

  const std::string readme = ReadAll(options.out_dir + "/README.txt");
  EXPECT_NE(readme.find("ynthetic"), std::string::npos);
  EXPECT_NE(readme.find("motiondb synth"), std::string::npos);
  EXPECT_NE(readme.find("seed 42"), std::string::npos);

  // No temporary files are left behind.
  for (const auto& entry :
       std::filesystem::recursive_directory_iterator(options.out_dir)) {
    EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos)
        << entry.path();
  }
  std::filesystem::remove_all(dir);
}

TEST(SynthTest, CorpusIsDeterministicAndPrefixStable) {
  const std::string dir = testing_util::MakeTempDir("synth-determinism");
  auto write = [&](const std::string& sub, uint64_t seed, int count,
                   std::vector<SynthFile>* files) {
    SynthOptions options;
    options.out_dir = dir + "/" + sub;
    options.count = count;
    options.seed = seed;
    options.styles = {"walk", "wave", "kick"};
    Status st = WriteSynthCorpus(options, files);
    ASSERT_TRUE(st.ok()) << st.ToString();
  };
  std::vector<SynthFile> a, b, c, small;
  write("a", 5, 6, &a);
  write("b", 5, 6, &b);
  write("c", 6, 6, &c);
  write("small", 5, 2, &small);
  ASSERT_EQ(a.size(), 6u);
  ASSERT_EQ(small.size(), 2u);
  EXPECT_EQ(a[1].style, "wave");
  EXPECT_EQ(a[3].name, "synth_walk_001");
  int differ = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const std::string bytes = ReadAll(a[i].path);
    EXPECT_EQ(bytes, ReadAll(b[i].path)) << a[i].name;
    if (bytes != ReadAll(c[i].path)) ++differ;
    if (i < small.size()) {
      EXPECT_EQ(bytes, ReadAll(small[i].path)) << a[i].name;
    }
  }
  EXPECT_EQ(differ, 6);
  EXPECT_EQ(ReadAll(dir + "/a/labels.csv"), ReadAll(dir + "/b/labels.csv"));
  EXPECT_NE(ReadAll(dir + "/a/labels.csv"), ReadAll(dir + "/c/labels.csv"));
  std::filesystem::remove_all(dir);
}

TEST(SynthTest, CorpusFilesMatchTheirLabelledTempo) {
  const std::string dir = testing_util::MakeTempDir("synth-tempo");
  SynthOptions options;
  options.out_dir = dir;
  options.count = 9;
  options.seed = 3;
  options.styles = {"walk", "run", "jump"};
  std::vector<SynthFile> files;
  ASSERT_TRUE(WriteSynthCorpus(options, &files).ok());
  for (const SynthFile& f : files) {
    Motion m;
    ASSERT_TRUE(ReadMotionFile(f.path, ReadOptions(), &m).ok());
    const double got =
        DominantFrequency(Coord(m, "LeftFoot", 1), m.fps, 0.2, 5);
    EXPECT_NEAR(got, f.tempo_hz, 0.1 * f.tempo_hz) << f.name;
  }
  std::filesystem::remove_all(dir);
}

TEST(SynthTest, CorpusRejectsBadOptions) {
  const std::string dir = testing_util::MakeTempDir("synth-bad");
  auto code = [&](SynthOptions o) {
    std::vector<SynthFile> files;
    return WriteSynthCorpus(o, &files).code();
  };
  SynthOptions ok;
  ok.out_dir = dir;
  ok.count = 1;
  const auto kBad = Status::Code::kInvalidArgument;
  SynthOptions o = ok;
  o.out_dir = "";
  EXPECT_EQ(code(o), kBad);
  o = ok;
  o.count = 0;
  EXPECT_EQ(code(o), kBad);
  o = ok;
  o.styles = {"walk", "moonwalk"};
  EXPECT_EQ(code(o), kBad);
  o = ok;
  o.min_seconds = 5;
  o.max_seconds = 4;
  EXPECT_EQ(code(o), kBad);
  o = ok;
  o.fps = 0;
  EXPECT_EQ(code(o), kBad);
  o = ok;
  o.min_seconds = o.max_seconds = 0.001;
  EXPECT_EQ(code(o), kBad);
  // Nothing was written for the rejected options.
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  EXPECT_EQ(code(ok), Status::Code::kOk);

  // A regular file where the directory should be: IOError naming it.
  const std::string blocker = dir + "/blocker";
  std::ofstream(blocker) << "x";
  o = ok;
  o.out_dir = blocker + "/corpus";
  std::vector<SynthFile> files;
  Status st = WriteSynthCorpus(o, &files);
  EXPECT_EQ(st.code(), Status::Code::kIOError);
  EXPECT_NE(st.message().find(blocker), std::string::npos) << st.message();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace motiondb
