#include "tests/test_util.h"

#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "core/io/motion_io.h"
#include "core/synth/synth.h"

namespace motiondb {
namespace testing_util {

std::string DataDir() {
  const char* env = std::getenv("MOTIONDB_DATA");
  if (env != nullptr && env[0] != '\0') return env;
  return std::string(MOTIONDB_SOURCE_DIR) + "/../shared/data";
}

bool HaveData() {
  return std::filesystem::exists(DataDir() + "/catalog.csv");
}

bool InCi() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string(ci) == "true";
}

std::string MakeTempDir(const std::string& prefix) {
  std::random_device rd;
  std::filesystem::path base = std::filesystem::temp_directory_path();
  for (int attempt = 0; attempt < 100; ++attempt) {
    std::filesystem::path p =
        base / (prefix + "-" + std::to_string(rd()) + std::to_string(attempt));
    std::error_code ec;
    if (std::filesystem::create_directory(p, ec)) return p.string();
  }
  return (base / prefix).string();
}

std::string DataPath(const std::string& relative) {
  return DataDir() + "/" + relative;
}

std::string BinaryDir() {
  const char* env = std::getenv("MOTIONDB_BINARY_DIR");
  if (env != nullptr && env[0] != '\0') return env;
  return MOTIONDB_BINARY_DIR;
}

Motion SynthMotion(const std::string& style, double seconds, uint64_t seed,
                   const std::string& name) {
  SynthStyleInfo info;
  EXPECT_TRUE(GetSynthStyleInfo(style, &info).ok());
  std::string text;
  Status st = GenerateSynthBvh(style, 0.5 * (info.min_tempo_hz + info.max_tempo_hz),
                               info.nominal_stride, seconds, 60, seed, &text);
  EXPECT_TRUE(st.ok()) << st.ToString();
  Motion m;
  st = ParseMotion(text, name + ".bvh", ReadOptions(), &m);
  EXPECT_TRUE(st.ok()) << st.ToString();
  return m;
}

}  // namespace testing_util
}  // namespace motiondb
