// Internal to index/: the 8-lane float vectors of the kd-tree's leaf
// filter (kdtree_index.cc) and the load of 8 one-byte codes into them, in
// a baseline and an AVX2 form (core/base/simd.h).
#ifndef MOTIONDB_INDEX_KDTREE_CODES_H_
#define MOTIONDB_INDEX_KDTREE_CODES_H_

#include <cstdint>
#include <cstring>

#if defined(__x86_64__)
#include <emmintrin.h>
#endif

#include "core/base/simd.h"

namespace motiondb {
namespace kdtree_internal {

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

}  // namespace kdtree_internal
}  // namespace motiondb

#endif  // MOTIONDB_INDEX_KDTREE_CODES_H_
