#include "index/blob_codec.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

namespace motiondb {
namespace {

TEST(PositionsCodecTest, RoundTripsToTheQuantumAndKeepsMissingSamples) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  Eigen::MatrixXd x(500, 6);
  for (int r = 0; r < x.rows(); ++r)
    for (int c = 0; c < x.cols(); ++c)
      x(r, c) = 800.0 * std::sin(0.02 * r + c) + (c - 3) * 1234.5 + 0.3 * noise(rng);
  x(0, 0) = x(17, 2) = x(18, 2) = x(499, 5) = std::numeric_limits<double>::quiet_NaN();
  x.col(4).setConstant(std::numeric_limits<double>::quiet_NaN());
  std::string blob;
  ASSERT_TRUE(EncodePositions(x, &blob).ok());
  // Smooth motion costs about two bytes a sample, not eight.
  EXPECT_LT(blob.size(), static_cast<size_t>(x.size()) * 3);
  Eigen::MatrixXd y;
  ASSERT_TRUE(DecodePositions(blob, "test", &y).ok());
  ASSERT_EQ(y.rows(), x.rows());
  ASSERT_EQ(y.cols(), x.cols());
  for (int r = 0; r < x.rows(); ++r) {
    for (int c = 0; c < x.cols(); ++c) {
      ASSERT_EQ(std::isnan(x(r, c)), std::isnan(y(r, c))) << r << "," << c;
      if (!std::isnan(x(r, c))) {
        EXPECT_LE(std::fabs(x(r, c) - y(r, c)), 0.5 * kPositionQuantumMm);
      }
    }
  }
}

TEST(PositionsCodecTest, EmptyMotionRoundTrips) {
  std::string blob;
  ASSERT_TRUE(EncodePositions(Eigen::MatrixXd(0, 3), &blob).ok());
  Eigen::MatrixXd y;
  ASSERT_TRUE(DecodePositions(blob, "test", &y).ok());
  EXPECT_EQ(y.rows(), 0);
  EXPECT_EQ(y.cols(), 3);
}

TEST(PositionsCodecTest, RejectsInfinityAndDamagedBlobs) {
  Eigen::MatrixXd x = Eigen::MatrixXd::Ones(10, 3);
  x(4, 1) = std::numeric_limits<double>::infinity();
  std::string blob;
  EXPECT_EQ(EncodePositions(x, &blob).code(), Status::Code::kInvalidArgument);
  x(4, 1) = 2.0;
  ASSERT_TRUE(EncodePositions(x, &blob).ok());
  Eigen::MatrixXd y;
  for (size_t cut : {size_t{0}, size_t{15}, blob.size() - 1}) {
    const Status st = DecodePositions(blob.substr(0, cut), "motion 'm' source", &y);
    EXPECT_EQ(st.code(), Status::Code::kCorruption) << cut;
    EXPECT_NE(st.message().find("motion 'm' source"), std::string::npos);
  }
  std::string flipped = blob;
  flipped[24] ^= 0x55;  // inside the first coordinate's block
  EXPECT_FALSE(DecodePositions(flipped, "m", &y).ok() && y.isApprox(x));
}

}  // namespace
}  // namespace motiondb
