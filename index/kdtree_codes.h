// Internal to index/: the kd-tree's leaf filter (kdtree_index.cc), which
// bounds the distance of 8 rows at a time from their one-byte codes, its
// 8-lane float vectors and the load of 8 codes into them, in a baseline
// and an AVX2 form (core/base/simd.h).
#ifndef MOTIONDB_INDEX_KDTREE_CODES_H_
#define MOTIONDB_INDEX_KDTREE_CODES_H_

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#if defined(__x86_64__)
#include <emmintrin.h>
#endif

#include "core/base/simd.h"
#include "core/features/features.h"
#include "index/feature_distance.h"

namespace motiondb {
namespace kdtree_internal {

// Rows per code block of a leaf: one 8-lane vector.
constexpr uint32_t kBlock = 8;

typedef float V8 __attribute__((vector_size(32)));
typedef int32_t V8i __attribute__((vector_size(32)));
typedef uint32_t V8u32 __attribute__((vector_size(32)));
typedef uint8_t V8u8 __attribute__((vector_size(8)));

// The codes p[0..7] as floats. An out-parameter: the ABI of a V8 return
// value depends on the instruction set (-Wpsabi). kAvx2 only inside a
// MOTIONDB_TARGET_AVX2 function. Not intrinsics there: this template is
// compiled for the baseline before it is inlined, and AVX2 intrinsics do
// not compile in baseline code. (__builtin_convertvector of the bytes
// would make 8 scalar conversions.)
template <bool kAvx2>
MOTIONDB_ALWAYS_INLINE inline void LoadCodes(const uint8_t* p, V8* out) {
  if constexpr (kAvx2) {
    // Each 32-bit word in four lanes, shifted per lane (vpsrlvd), masked,
    // converted (vcvtdq2ps).
    uint32_t w[2];
    std::memcpy(w, p, sizeof(w));
    const V8u32 words = {w[0], w[0], w[0], w[0], w[1], w[1], w[1], w[1]};
    const V8u32 shifts = {0, 8, 16, 24, 0, 8, 16, 24};
    *out = __builtin_convertvector((words >> shifts) & 0xffu, V8);
  } else {
#if defined(__x86_64__)
    // SSE2, the x86-64 baseline: zero-extend by unpacking with zeros.
    const __m128i bytes = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p));
    const __m128i zero = _mm_setzero_si128();
    const __m128i words = _mm_unpacklo_epi8(bytes, zero);
    const __m128 lo = _mm_cvtepi32_ps(_mm_unpacklo_epi16(words, zero));
    const __m128 hi = _mm_cvtepi32_ps(_mm_unpackhi_epi16(words, zero));
    std::memcpy(out, &lo, sizeof(lo));
    std::memcpy(reinterpret_cast<char*>(out) + sizeof(lo), &hi, sizeof(hi));
#else
    V8u8 c8;
    std::memcpy(&c8, p, sizeof(c8));
    *out = __builtin_convertvector(c8, V8);
#endif
  }
}

// A cheap float lower bound of WeightedDistance from a leaf's codes, to
// skip most leaf rows without reading their floats. Per dimension the
// bound is the distance from the query to the code's interval, shrunk by
// a margin e (2^-19 of the magnitudes involved, far above the float
// rounding of encoding and of the interval arithmetic), so it never
// exceeds |q - x|. With weights scaled by 1 / max weight (rounded down),
// the float sum of weighted squared bounds is within a relative 2e-6 of
// its exact value / max weight, plus ~1e-37 absolute from underflow; so a
// row whose sum exceeds Threshold(worst) (the k-th distance grown by
// kFilterRelative and kFilterAbsolute, then scaled) is farther than it.
// Sums over a subset of the parts are lower bounds too, so a block is
// dropped as soon as every row in it is over the threshold, parts taken by
// descending weight; zero-weight parts add exactly nothing and are never
// read. Every row not dropped gets the exact distance from its floats, so
// results stay bit-identical to brute force. A non-finite float sum (huge
// features) drops nothing.
constexpr double kFilterRelative = 1e-5;
constexpr double kFilterAbsolute = 1e-35;

class LeafFilter {
 public:
  explicit LeafFilter(const feature_internal::PreparedQuery& pq) : pq_(pq) {
    double wmax = 0.0;
    for (int d = 0; d < kFeatureDims; ++d) wmax = std::max(wmax, pq.dim_weight[d]);
    for (int d = 0; d < kFeatureDims; ++d) {
      q_[d] = static_cast<float>(pq.q[d]);  // exact: the query is float
      w_[d] = 0.f;
      if (wmax > 0) {
        const double exact = pq.dim_weight[d] / wmax;
        float f = static_cast<float>(exact);
        if (static_cast<double>(f) > exact) f = std::nextafter(f, 0.f);
        w_[d] = f;
      }
    }
    scale_ = wmax * (1.0 - kFilterRelative);
    slack_ = wmax * kFilterAbsolute;
  }

  // The float sum above which a row is certainly farther than `worst`:
  // sum > t implies sum * scale_ - slack_ > worst. +inf (drop nothing)
  // while fewer than k rows are held or without any weight.
  float Threshold(double worst) const {
    if (!(scale_ > 0) || !(worst < std::numeric_limits<double>::infinity()))
      return std::numeric_limits<float>::infinity();
    const double t = (worst + slack_) / scale_ * (1.0 + 1e-9);
    if (!(t < std::numeric_limits<float>::max()))
      return std::numeric_limits<float>::infinity();
    float f = static_cast<float>(t);
    if (static_cast<double>(f) < t) f = std::nextafter(f, std::numeric_limits<float>::infinity());
    return f;
  }

  // Per-leaf constants: with xl = lo + c step the code's low end, the
  // bound is max(xl - qa, qb - xl, 0) where qa = q + e, qb = q - step - e.
  void PrepareLeaf(const float* leaf_lo, const float* leaf_step) {
    for (int a = 0; a < pq_.num_active; ++a) {
      for (int j = 0; j < kFeaturesPerPart; ++j) {
        const int d = pq_.active[a] * kFeaturesPerPart + j;
        const float lo = leaf_lo[d], step = leaf_step[d], q = q_[d];
        const float m = std::max(std::max(std::fabs(lo), std::fabs(lo) + 256.f * step),
                                 std::fabs(q));
        const float e = m * 0x1p-19f + std::numeric_limits<float>::min() * 16.f;
        lo_[d] = lo;
        step_[d] = step;
        qa_[d] = q + e;
        qb_[d] = (q - step) - e;
      }
    }
  }

  // Bounds of the block of kBlock rows whose codes start at `codes` (column
  // stride `stride`) over the active parts in order, until every lane
  // exceeds `threshold`. Returns true if the whole block can be dropped;
  // else *sums holds the bounds summed over all active parts. Always
  // inlined, so that it takes the instruction set of its caller.
  template <bool kAvx2>
  MOTIONDB_ALWAYS_INLINE bool DropBlock(const uint8_t* codes, uint32_t stride, float threshold, V8* sums) const {
    const V8 zero = {0, 0, 0, 0, 0, 0, 0, 0};
    V8 acc = zero;
    const V8 thr = zero + threshold;
    const V8 inf = zero + std::numeric_limits<float>::infinity();
    for (int a = 0; a < pq_.num_active; ++a) {
      const int base = pq_.active[a] * kFeaturesPerPart;
      for (int j = 0; j < kFeaturesPerPart; ++j) {
        const int d = base + j;
        V8 c;
        LoadCodes<kAvx2>(codes + static_cast<size_t>(d) * stride, &c);
        const V8 xl = lo_[d] + c * step_[d];
        const V8 da = xl - qa_[d];
        const V8 db = qb_[d] - xl;
        V8 diff = da > db ? da : db;
        diff = diff > zero ? diff : zero;
        acc += w_[d] * (diff * diff);
      }
      const V8i far = (acc > thr) & (acc < inf);
      if (AllSet(far)) return true;
    }
    *sums = acc;
    return false;
  }

 private:
  MOTIONDB_ALWAYS_INLINE static bool AllSet(const V8i& m) {
    int32_t all = -1;
    for (int i = 0; i < static_cast<int>(kBlock); ++i) all &= m[i];
    return all != 0;
  }

  const feature_internal::PreparedQuery& pq_;
  float q_[kFeatureDims];
  float w_[kFeatureDims];
  float lo_[kFeatureDims], step_[kFeatureDims], qa_[kFeatureDims], qb_[kFeatureDims];
  double scale_ = 0.0, slack_ = 0.0;
};

}  // namespace kdtree_internal
}  // namespace motiondb

#endif  // MOTIONDB_INDEX_KDTREE_CODES_H_
