// retrieval_bench's labelled items and the descriptors it compares with
// (baseline (a) and the --dump file); a helper of that one executable.
#ifndef MOTIONDB_BENCH_RETRIEVAL_BASELINES_H_
#define MOTIONDB_BENCH_RETRIEVAL_BASELINES_H_

#include <string>
#include <vector>

#include "core/base/motion.h"
#include "core/base/status.h"
#include "index/catalog.h"

namespace motiondb {
namespace bench {

struct Item {
  std::string name;
  std::string label;
  Motion motion;
};

// Baseline (a): per part, the peak of the summed power spectrum of the
// root-relative velocities of its points (0.25 .. 8 Hz), as log2 Hz.
std::vector<double> FftFeatures(const Motion& m);

// Per motion: label, stored features, FFT features, and the mean and
// standard deviation of each normalised part trajectory (30 Hz).
Status DumpDescriptors(const std::string& path, const std::vector<Item>& items,
                       const std::vector<StoredMotion>& stored);

}  // namespace bench
}  // namespace motiondb

#endif  // MOTIONDB_BENCH_RETRIEVAL_BASELINES_H_
