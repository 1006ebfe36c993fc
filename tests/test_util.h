// Helpers shared by every test binary: where the shared data lives.
#ifndef MOTIONDB_TESTS_TEST_UTIL_H_
#define MOTIONDB_TESTS_TEST_UTIL_H_

#include <cstdint>
#include <string>

#include "core/base/motion.h"

namespace motiondb {
namespace testing_util {

// $MOTIONDB_DATA, else ../shared/data relative to the source tree.
std::string DataDir();
// True when DataDir() holds catalog.csv.
bool HaveData();
// Inside a test: fails under CI=true when the data folder is missing,
// otherwise skips the test. Use as: MOTIONDB_REQUIRE_DATA();
#define MOTIONDB_REQUIRE_DATA()                                              \
  do {                                                                       \
    if (!::motiondb::testing_util::HaveData()) {                             \
      if (::motiondb::testing_util::InCi()) {                                \
        FAIL() << "motion data not found at "                                \
               << ::motiondb::testing_util::DataDir()                        \
               << " (set MOTIONDB_DATA); CI requires it";                    \
      } else {                                                               \
        GTEST_SKIP() << "motion data not found at "                          \
                     << ::motiondb::testing_util::DataDir();                 \
      }                                                                      \
    }                                                                        \
  } while (0)
bool InCi();
// A fresh empty directory under the system temp dir.
std::string MakeTempDir(const std::string& prefix);
// Path of a file in the data dir.
std::string DataPath(const std::string& relative);
// Directory holding built binaries (motiondb, motiondb-server).
std::string BinaryDir();
// A synthetic BVH clip of `style` (core/synth/synth.h) at the style's middle
// tempo and nominal stride, 60 fps, parsed as `name`.bvh; a failure is a
// test failure (EXPECT).
Motion SynthMotion(const std::string& style, double seconds, uint64_t seed,
                   const std::string& name);

}  // namespace testing_util
}  // namespace motiondb

#endif  // MOTIONDB_TESTS_TEST_UTIL_H_
