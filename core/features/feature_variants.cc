// Transforms of feature vectors that queries use to match variants of a
// motion: its mirror image and its motion at another tempo.
#include <algorithm>
#include <limits>
#include <vector>

#include "core/features/features.h"

namespace motiondb {

int MirrorPart(int part) {
  switch (static_cast<BodyPart>(part)) {
    case BodyPart::kLeftArm: return static_cast<int>(BodyPart::kRightArm);
    case BodyPart::kRightArm: return static_cast<int>(BodyPart::kLeftArm);
    case BodyPart::kLeftLeg: return static_cast<int>(BodyPart::kRightLeg);
    case BodyPart::kRightLeg: return static_cast<int>(BodyPart::kLeftLeg);
    default: return part;
  }
}

std::vector<float> MirrorFeatures(const std::vector<float>& features) {
  std::vector<float> out(features.size());
  for (int p = 0; p < kNumBodyParts; ++p) {
    const int from = MirrorPart(p);
    for (int j = 0; j < kFeaturesPerPart; ++j) {
      const size_t src = static_cast<size_t>(from * kFeaturesPerPart + j);
      const size_t dst = static_cast<size_t>(p * kFeaturesPerPart + j);
      if (src >= features.size() || dst >= features.size()) continue;
      out[dst] = kLateralFeature[j] ? -features[src] : features[src];
    }
  }
  return out;
}

namespace {
constexpr double kFloatMax = std::numeric_limits<float>::max();
}  // namespace

std::vector<float> TempoFreeFeatures(const std::vector<float>& features) {
  std::vector<float> out = features;
  if (static_cast<int>(features.size()) != kFeatureDims) return out;
  bool present[kNumBodyParts] = {};
  double sum = 0.0;
  int count = 0;
  for (int p = 0; p < kNumBodyParts; ++p) {
    const float* f = features.data() + p * kFeaturesPerPart;
    for (int j = 0; j < kFeaturesPerPart; ++j) present[p] = present[p] || f[j] != 0.0f;
    if (!present[p]) continue;
    sum += f[0];
    ++count;
  }
  if (count == 0) return out;
  const double mean = sum / count;
  for (int p = 0; p < kNumBodyParts; ++p) {
    if (!present[p]) continue;
    float& r = out[static_cast<size_t>(p * kFeaturesPerPart)];
    const double centred = static_cast<double>(r) - mean;
    r = static_cast<float>(std::max(-kFloatMax, std::min(kFloatMax, centred)));
  }
  return out;
}

}  // namespace motiondb
