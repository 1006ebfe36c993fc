#include "core/io/c3d_reader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "tests/test_util.h"

namespace motiondb {
namespace c3d {
namespace {

// Writes C3D bytes in any of the three processor formats.
class C3dBuilder {
 public:
  explicit C3dBuilder(Processor p) : proc_(p) {}

  void Int16(std::string* out, int v) const {
    const uint16_t u = static_cast<uint16_t>(static_cast<int16_t>(v));
    if (proc_ == Processor::kMips) {
      out->push_back(static_cast<char>(u >> 8));
      out->push_back(static_cast<char>(u & 0xff));
    } else {
      out->push_back(static_cast<char>(u & 0xff));
      out->push_back(static_cast<char>(u >> 8));
    }
  }
  void Float(std::string* out, float f) const {
    uint32_t bits;
    if (proc_ == Processor::kDec && f != 0.0f) {
      const float g = f * 4.0f;
      std::memcpy(&bits, &g, 4);
      // Words swapped, each little-endian.
      out->push_back(static_cast<char>((bits >> 16) & 0xff));
      out->push_back(static_cast<char>((bits >> 24) & 0xff));
      out->push_back(static_cast<char>(bits & 0xff));
      out->push_back(static_cast<char>((bits >> 8) & 0xff));
      return;
    }
    std::memcpy(&bits, &f, 4);
    if (proc_ == Processor::kMips) {
      for (int s = 24; s >= 0; s -= 8)
        out->push_back(static_cast<char>(bits >> s));
    } else {
      for (int s = 0; s <= 24; s += 8)
        out->push_back(static_cast<char>(bits >> s));
    }
  }

  // One parameter record; `group_id` > 0. `data` in file byte order.
  void Param(int group_id, const std::string& name, int type,
             const std::vector<int>& dims, const std::string& data,
             bool last = false) {
    std::string rec;
    rec.push_back(static_cast<char>(name.size()));
    rec.push_back(static_cast<char>(group_id));
    rec += name;
    std::string body;
    body.push_back(static_cast<char>(type));
    body.push_back(static_cast<char>(dims.size()));
    for (int d : dims) body.push_back(static_cast<char>(d));
    body += data;
    body.push_back(0);  // description length
    Int16(&rec, last ? 0 : static_cast<int>(body.size() + 2));
    params_ += rec + body;
  }
  void Group(int id, const std::string& name) {
    std::string rec;
    rec.push_back(static_cast<char>(name.size()));
    rec.push_back(static_cast<char>(-id));
    rec += name;
    Int16(&rec, 3);
    rec.push_back(0);  // description length
    params_ += rec;
  }
  std::string Ints(const std::vector<int>& v) const {
    std::string s;
    for (int x : v) Int16(&s, x);
    return s;
  }
  std::string Floats(const std::vector<float>& v) const {
    std::string s;
    for (float x : v) Float(&s, x);
    return s;
  }

  // Header + parameter blocks (starting at block 2) + `data` from the
  // following block.
  std::string Build(int points, int analog_per_frame, int frames, float scale,
                    float rate, const std::string& data) const {
    std::string section;
    section.push_back(1);
    section.push_back(0x50);
    const size_t blocks = (params_.size() + 4 + 1 + 511) / 512;
    section.push_back(static_cast<char>(blocks));
    section.push_back(static_cast<char>(static_cast<int>(proc_)));
    section += params_;
    section.push_back(0);  // end marker (name length 0)
    section.resize(blocks * 512, '\0');
    std::string h;
    h.push_back(2);
    h.push_back(0x50);
    Int16(&h, points);
    Int16(&h, analog_per_frame);
    Int16(&h, 1);
    Int16(&h, frames);
    Int16(&h, 0);
    Float(&h, scale);
    Int16(&h, static_cast<int>(2 + blocks));
    Int16(&h, analog_per_frame);
    Float(&h, rate);
    h.resize(512, '\0');
    std::string file = h + section + data;
    file.resize((file.size() + 511) / 512 * 512, '\0');
    return file;
  }

 private:
  Processor proc_;
  std::string params_;
};

// Two points over two frames, float or int storage, one analog channel
// (2 samples per frame) that must be skipped; point B is missing in frame 1.
std::string TwoPointFile(Processor proc, bool floats, const char* units) {
  C3dBuilder b(proc);
  const float scale = floats ? -0.5f : 0.5f;
  b.Group(1, "POINT");
  b.Group(2, "ANALOG");
  b.Param(1, "USED", 2, {}, b.Ints({2}));
  b.Param(1, "SCALE", 4, {}, b.Floats({scale}));
  b.Param(1, "RATE", 4, {}, b.Floats({100.0f}));
  b.Param(1, "LABELS", -1, {4, 2}, "LFHDRKNE");
  b.Param(1, "UNITS", -1, {static_cast<int>(std::strlen(units))}, units);
  b.Param(2, "USED", 2, {}, b.Ints({1}));
  b.Param(2, "RATE", 4, {}, b.Floats({200.0f}), /*last=*/true);
  // Frame rows: A(x,y,z,res) B(x,y,z,res) analog(2 samples).
  const std::vector<std::vector<float>> rows = {
      {10, 20, 30, 0, 1, 2, 3, -1, 7777, 8888},
      {12, 22, 32, 1, 4, 6, 8, 2, 7777, 8888},
  };
  std::string data;
  for (const auto& row : rows) {
    for (size_t i = 0; i < row.size(); ++i) {
      const bool coord = i < 8 && i % 4 != 3;
      if (floats) {
        b.Float(&data, row[i]);
      } else {
        // int16 coordinates are stored divided by the scale.
        b.Int16(&data, static_cast<int>(coord ? row[i] / 0.5f : row[i]));
      }
    }
  }
  return b.Build(2, 2, 2, scale, 100.0f, data);
}

void ExpectTwoPoints(const Motion& m, double unit) {
  ASSERT_EQ(m.frames(), 2);
  ASSERT_EQ(m.points(), 2);
  EXPECT_EQ(m.point_names, (std::vector<std::string>{"LFHD", "RKNE"}));
  EXPECT_EQ(m.fps, 100.0);
  EXPECT_DOUBLE_EQ(m.positions(0, 0), 10 * unit);
  EXPECT_DOUBLE_EQ(m.positions(0, 2), 30 * unit);
  EXPECT_TRUE(std::isnan(m.positions(0, 3)));  // residual -1
  EXPECT_TRUE(std::isnan(m.positions(0, 5)));
  EXPECT_DOUBLE_EQ(m.positions(1, 3), 4 * unit);  // after the analog block
  EXPECT_DOUBLE_EQ(m.positions(1, 5), 8 * unit);
  EXPECT_EQ(m.point_parts[0], static_cast<int>(BodyPart::kHead));
  EXPECT_EQ(m.point_parts[1], static_cast<int>(BodyPart::kRightLeg));
}

TEST(C3dTest, EveryProcessorAndStorage) {
  for (Processor p : {Processor::kIntel, Processor::kDec, Processor::kMips}) {
    for (bool floats : {false, true}) {
      SCOPED_TRACE(std::to_string(static_cast<int>(p)) +
                   (floats ? " float" : " int"));
      Motion m;
      const Status s =
          ReadC3d(TwoPointFile(p, floats, "mm"), "two.c3d", ReadOptions(), &m);
      ASSERT_TRUE(s.ok()) << s.ToString();
      EXPECT_EQ(m.source_format, "c3d");
      ExpectTwoPoints(m, 1.0);
    }
  }
}

TEST(C3dTest, UnitsBecomeMillimetres) {
  Motion m;
  ASSERT_TRUE(ReadC3d(TwoPointFile(Processor::kIntel, true, "m "), "two.c3d",
                      ReadOptions(), &m)
                  .ok());
  ExpectTwoPoints(m, 1000.0);
  ASSERT_TRUE(ReadC3d(TwoPointFile(Processor::kIntel, true, "cm"), "two.c3d",
                      ReadOptions(), &m)
                  .ok());
  ExpectTwoPoints(m, 10.0);
  // Truncated "mete" (Peak Performance) is metres.
  ASSERT_TRUE(ReadC3d(TwoPointFile(Processor::kIntel, true, "mete"), "two.c3d",
                      ReadOptions(), &m)
                  .ok());
  ExpectTwoPoints(m, 1000.0);
  ReadOptions mm;
  mm.unit_scale_mm = 1.0;
  ASSERT_TRUE(
      ReadC3d(TwoPointFile(Processor::kIntel, true, "m"), "two.c3d", mm, &m)
          .ok());
  ExpectTwoPoints(m, 1.0);
}

// Review finding: float POINT:USED / POINT:FRAMES of 1e12 overflowed the
// 64-bit layout size (wrapping to a "fitting" size); such counts are now
// ignored and the header's reading is used.
TEST(C3dTest, AbsurdParameterCountsAreIgnored) {
  C3dBuilder b(Processor::kIntel);
  b.Group(1, "POINT");
  b.Group(2, "ANALOG");
  b.Param(1, "USED", 4, {}, b.Floats({1e12f}));
  b.Param(1, "FRAMES", 4, {}, b.Floats({4e12f}));
  b.Param(2, "USED", 4, {}, b.Floats({1e12f}));
  b.Param(2, "RATE", 4, {}, b.Floats({1e17f}), /*last=*/true);
  std::string data;
  for (float v : {1.0f, 2.0f, 3.0f, 0.0f}) b.Float(&data, v);
  const std::string file = b.Build(1, 0, 1, -1.0f, 10.0f, data);
  Motion m;
  const Status s = ReadC3d(file, "x.c3d", ReadOptions(), &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(m.frames(), 1);
  EXPECT_EQ(m.points(), 1);
}

TEST(C3dTest, DecFloats) {
  // 1.0 in VAX F: exponent 129, mantissa 0 -> bytes 80 40 00 00.
  const unsigned char one[4] = {0x80, 0x40, 0x00, 0x00};
  EXPECT_EQ(DecodeFloat(one, Processor::kDec), 1.0f);
  const unsigned char minus_half[4] = {0x00, 0xC0, 0x00, 0x00};
  EXPECT_EQ(DecodeFloat(minus_half, Processor::kDec), -0.5f);
  const unsigned char zero[4] = {0, 0, 0, 0};
  EXPECT_EQ(DecodeFloat(zero, Processor::kDec), 0.0f);
  const unsigned char big_endian_two[4] = {0x40, 0x00, 0x00, 0x00};
  EXPECT_EQ(DecodeFloat(big_endian_two, Processor::kMips), 2.0f);
}

std::string ErrorOf(const std::string& bytes) {
  Motion m;
  const Status s = ReadC3d(bytes, "x.c3d", ReadOptions(), &m);
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument) << s.ToString();
  return s.message();
}

TEST(C3dTest, ClearErrors) {
  EXPECT_EQ(ErrorOf("abc"),
            "x.c3d: not a C3D file: 3 bytes, shorter than the 512-byte header");
  std::string good = TwoPointFile(Processor::kIntel, true, "mm");
  std::string bad = good;
  bad[1] = 'X';
  EXPECT_EQ(ErrorOf(bad),
            "x.c3d: byte 1: not a C3D file: header key is 0x58, expected 0x50");
  bad = good;
  bad[512 + 3] = 0;
  EXPECT_EQ(ErrorOf(bad),
            "x.c3d: byte 515: unknown processor type 0x00 (0; expected 84 "
            "Intel, 85 DEC or 86 SGI)");
  bad = good;
  bad[0] = 100;
  EXPECT_NE(ErrorOf(bad).find("x.c3d: byte 0: parameter section pointer 100 "
                              "lies past the end of the file"),
            std::string::npos);
  bad = good.substr(0, 1024 + 20);  // not one complete frame
  EXPECT_NE(ErrorOf(bad).find("x.c3d: byte 1024: file is truncated: 2 frames "
                              "of 40 bytes"),
            std::string::npos)
      << ErrorOf(bad);
}

TEST(C3dTest, TruncatedFileReadsItsCompleteFramesWithAWarning) {
  const std::string good = TwoPointFile(Processor::kIntel, true, "mm");
  Motion m;
  const Status s =
      ReadC3d(good.substr(0, 1024 + 40), "x.c3d", ReadOptions(), &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(m.frames(), 1);
  EXPECT_DOUBLE_EQ(m.positions(0, 0), 10.0);
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_EQ(m.warnings[0],
            "file is truncated: 2 frames stated, 1 complete frames in its "
            "1064 bytes; read those");
  ASSERT_TRUE(ReadC3d(good, "x.c3d", ReadOptions(), &m).ok());
  EXPECT_TRUE(m.warnings.empty());
}

TEST(C3dTest, ResidualsOfValidSamplesAreKeptAsStored) {
  for (bool floats : {true, false}) {
    SCOPED_TRACE(floats);
    Motion m;
    Eigen::MatrixXf residuals;
    ASSERT_TRUE(ReadC3d(TwoPointFile(Processor::kIntel, floats, "mm"), "x.c3d",
                        ReadOptions(), &m, &residuals)
                    .ok());
    ASSERT_EQ(residuals.rows(), 2);
    ASSERT_EQ(residuals.cols(), 2);
    EXPECT_EQ(residuals(0, 0), 0.0f);
    EXPECT_TRUE(std::isnan(residuals(0, 1)));  // residual -1: missing
    EXPECT_EQ(residuals(1, 0), 1.0f);
    EXPECT_EQ(residuals(1, 1), 2.0f);
  }
}

// ezc3d's test file claims 1149 frames and holds 29; ezc3d reads those 29.
TEST(C3dTest, TruncatedOptotrakReadsLikeEzc3d) {
  MOTIONDB_REQUIRE_DATA();
  Motion m;
  const Status s = ReadMotionFile(
      testing_util::DataPath("ezc3d_testfiles/Optotrak.c3d"), ReadOptions(), &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(m.frames(), 29);
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_NE(m.warnings[0].find("1149 frames stated, 29 complete frames"),
            std::string::npos)
      << m.warnings[0];
}

// c3d.org sample_01 and sample_02 hold the same capture as Intel, DEC and
// SGI files, each as int16 and as float: per storage the byte orders must
// agree exactly, and int vs float within the int16 quantum.
void ExpectSameData(const std::vector<std::string>& files, double tolerance) {
  Motion ref;
  ASSERT_TRUE(
      ReadMotionFile(testing_util::DataPath(files[0]), ReadOptions(), &ref)
          .ok());
  ASSERT_GT(ref.frames(), 0);
  for (size_t i = 1; i < files.size(); ++i) {
    SCOPED_TRACE(files[i]);
    Motion m;
    const Status s =
        ReadMotionFile(testing_util::DataPath(files[i]), ReadOptions(), &m);
    ASSERT_TRUE(s.ok()) << s.ToString();
    ASSERT_EQ(m.frames(), ref.frames());
    ASSERT_EQ(m.point_names, ref.point_names);
    EXPECT_EQ(m.fps, ref.fps);
    double worst = 0.0;
    int nan_mismatch = 0;
    for (Eigen::Index r = 0; r < m.positions.rows(); ++r) {
      for (Eigen::Index c = 0; c < m.positions.cols(); ++c) {
        const double a = ref.positions(r, c), b = m.positions(r, c);
        if (std::isnan(a) != std::isnan(b)) {
          ++nan_mismatch;
        } else if (!std::isnan(a)) {
          worst = std::max(worst, std::fabs(a - b));
        }
      }
    }
    EXPECT_EQ(nan_mismatch, 0);
    EXPECT_LE(worst, tolerance);
  }
}

TEST(C3dDataTest, ByteOrderVariantsGiveIdenticalPositions) {
  MOTIONDB_REQUIRE_DATA();
  ExpectSameData({"c3d_org_samples/sample_01/Eb015pi.c3d",
                  "c3d_org_samples/sample_01/Eb015si.c3d",
                  "c3d_org_samples/sample_01/Eb015vi.c3d"},
                 0.0);
  ExpectSameData({"c3d_org_samples/sample_01/Eb015pr.c3d",
                  "c3d_org_samples/sample_01/Eb015sr.c3d",
                  "c3d_org_samples/sample_01/Eb015vr.c3d"},
                 0.0);
  ExpectSameData({"c3d_org_samples/sample_02/pc_int.c3d",
                  "c3d_org_samples/sample_02/sgi_int.c3d"},
                 0.0);
  // dec_int.c3d was written an hour before the others: 214 of its raw
  // int16 words differ by one count (rounding), so one quantum (0.281 mm).
  ExpectSameData({"c3d_org_samples/sample_02/pc_int.c3d",
                  "c3d_org_samples/sample_02/dec_int.c3d"},
                 0.282);
  ExpectSameData({"c3d_org_samples/sample_02/pc_real.c3d",
                  "c3d_org_samples/sample_02/sgi_real.c3d",
                  "c3d_org_samples/sample_02/dec_real.c3d"},
                 0.0);
  // int16 vs float of the same data: within one quantum (|POINT:SCALE|).
  ExpectSameData({"c3d_org_samples/sample_01/Eb015pr.c3d",
                  "c3d_org_samples/sample_01/Eb015pi.c3d"},
                 0.0834);
  ExpectSameData({"c3d_org_samples/sample_02/pc_real.c3d",
                  "c3d_org_samples/sample_02/pc_int.c3d"},
                 0.282);
}

// Reads a file of the shared data set into *bytes.
void ReadSample(const std::string& relative_path, std::string* bytes) {
  ASSERT_TRUE(
      ReadFileBytes(testing_util::DataPath(relative_path), bytes).ok());
}

TEST(C3dDataTest, DocumentedFallbacks) {
  MOTIONDB_REQUIRE_DATA();
  C3dData c;
  std::string bytes;
  // PhaseSpace: no parameters at all; the header describes the data.
  ASSERT_NO_FATAL_FAILURE(
      ReadSample("c3d_org_samples/sample_20/phasespace_sample.c3d", &bytes));
  Status s = ParseC3d(bytes, "phasespace_sample.c3d", &c);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_TRUE(c.parameters.empty());
  EXPECT_EQ(c.frames, 701);
  EXPECT_EQ(c.rate, 30.0);
  EXPECT_EQ(c.labels[0], "point1");

  // A parameter section ending in a junk record keeps what came before.
  ASSERT_NO_FATAL_FAILURE(
      ReadSample("c3d_org_samples/sample_18/bad_parameter_section.c3d",
                 &bytes));
  s = ParseC3d(bytes, "bad_parameter_section.c3d", &c);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(c.frames, 332);
  EXPECT_EQ(c.rate, 120.0);
  EXPECT_NE(c.Find("POINT", "LABELS"), nullptr);

  // SIMI: every residual -1 but real coordinates, in metres without
  // POINT:UNITS.
  ASSERT_NO_FATAL_FAILURE(
      ReadSample("c3d_org_samples/sample_16/basketball.c3d", &bytes));
  s = ParseC3d(bytes, "basketball.c3d", &c);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_TRUE(c.residuals_ignored);
  EXPECT_EQ(c.unit_scale_mm, 1000.0);
  EXPECT_TRUE(c.positions.allFinite());

  // MotionMonitor: the header's analog count is per-channel only; the
  // parameters' count is what fits the file.
  ASSERT_NO_FATAL_FAILURE(
      ReadSample("c3d_org_samples/sample_24/MotionMonitorC3D.c3d", &bytes));
  s = ParseC3d(bytes, "MotionMonitorC3D.c3d", &c);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(c.frames, 840);
  EXPECT_EQ(c.analog_per_frame, 112);

  // Vicon PlugInGait outputs (angles, forces, moments, powers) are not
  // positions: 89 points, 34 of them model outputs.
  ASSERT_NO_FATAL_FAILURE(
      ReadSample("c3d_org_samples/sample_23/Vicon_analysis.c3d", &bytes));
  s = ParseC3d(bytes, "Vicon_analysis.c3d", &c);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(c.model_outputs_dropped, 34);
  EXPECT_EQ(c.labels.size(), 55u);
  EXPECT_EQ(c.positions.cols(), 3 * 55);

  // SIMI giant.c3d marks gaps with -1e9 (and residual -1 everywhere).
  ASSERT_NO_FATAL_FAILURE(
      ReadSample("c3d_org_samples/sample_16/giant.c3d", &bytes));
  s = ParseC3d(bytes, "giant.c3d", &c);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_TRUE(c.residuals_ignored);
  EXPECT_LT(c.positions.array()
                .isNaN()
                .select(0.0, c.positions.array())
                .abs()
                .maxCoeff(),
            100.0);

  // Float residual 65535.0 is the word 0xFFFF = -1: invalid. In
  // 16bitanalog.c3d every point is so flagged (and zero): an error.
  ASSERT_NO_FATAL_FAILURE(
      ReadSample("c3d_org_samples/sample_07/16bitanalog.c3d", &bytes));
  s = ParseC3d(bytes, "16bitanalog.c3d", &c);
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(s.message().find("16bitanalog.c3d: no valid 3D samples"),
            std::string::npos)
      << s.message();
}

TEST(C3dDataTest, CmuMarkersHaveBodyParts) {
  MOTIONDB_REQUIRE_DATA();
  Motion m;
  const Status s = ReadMotionFile(
      testing_util::DataPath("numediart_mocaprecovery/85_02.c3d"),
      ReadOptions(), &m);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(m.frames(), 810);
  EXPECT_EQ(m.points(), 41);
  int unknown = 0;
  std::string names;
  for (int p = 0; p < m.points(); ++p) {
    if (m.point_parts[p] < 0) {
      ++unknown;
      names += m.point_names[p] + " ";
    }
  }
  EXPECT_EQ(unknown, 0) << names;
}

}  // namespace
}  // namespace c3d
}  // namespace motiondb
