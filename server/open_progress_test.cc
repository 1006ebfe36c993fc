// OpenReporter: the startup lines while the store opens.
#include "server/open_progress.h"

#include <chrono>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace motiondb {
namespace {

OpenProgress At(OpenProgress::Stage stage, int64_t done, int64_t total) {
  OpenProgress p;
  p.stage = stage;
  p.done = done;
  p.total = total;
  return p;
}

// The lines of `text` without their ", N.N s" tails.
std::string WithoutTimes(const std::string& text) {
  std::istringstream in(text);
  std::string line, out;
  while (std::getline(in, line)) out += line.substr(0, line.rfind(", ")) + "\n";
  return out;
}

TEST(OpenProgressTest, DescribesEachStage) {
  EXPECT_EQ(DescribeOpenProgress(At(OpenProgress::Stage::kRecomputing, 20, 100)),
            "recomputing the features of 20 of 100 motions");
  EXPECT_EQ(DescribeOpenProgress(At(OpenProgress::Stage::kIndexing, 5, 9)),
            "indexing 5 of 9 motions");
}

// Each stage's first and last report always make a line; those between
// only once the interval has passed.
TEST(OpenProgressTest, PrintsEachStagesEndsAndAtMostOneLinePerInterval) {
  std::ostringstream slow, every;
  OpenReporter hourly(nullptr, &slow, std::chrono::hours(1));
  OpenReporter always(nullptr, &every, std::chrono::seconds(0));
  for (OpenProgress::Stage stage : {OpenProgress::Stage::kRecomputing,
                                    OpenProgress::Stage::kIndexing}) {
    for (int done = 0; done <= 3; ++done) {
      EXPECT_TRUE(hourly.Report(At(stage, done, 3)).ok());
      EXPECT_TRUE(always.Report(At(stage, done, 3)).ok());
    }
  }
  EXPECT_EQ(WithoutTimes(slow.str()),
            "opening: recomputing the features of 0 of 3 motions\n"
            "opening: recomputing the features of 3 of 3 motions\n"
            "opening: indexing 0 of 3 motions\n"
            "opening: indexing 3 of 3 motions\n");
  EXPECT_EQ(WithoutTimes(every.str()),
            "opening: recomputing the features of 0 of 3 motions\n"
            "opening: recomputing the features of 1 of 3 motions\n"
            "opening: recomputing the features of 2 of 3 motions\n"
            "opening: recomputing the features of 3 of 3 motions\n"
            "opening: indexing 0 of 3 motions\n"
            "opening: indexing 1 of 3 motions\n"
            "opening: indexing 2 of 3 motions\n"
            "opening: indexing 3 of 3 motions\n");
  EXPECT_NE(slow.str().find(" s\n"), std::string::npos) << slow.str();
}

}  // namespace
}  // namespace motiondb
