// Run-time choice of the SIMD code path. Binaries are built for the
// baseline of their architecture (x86-64: SSE2 only); a hot kernel that
// gains from AVX2 is compiled a second time in the same source file, in a
// function marked MOTIONDB_TARGET_AVX2, and each call picks one of the two
// copies with UseAvx2(). Only hand-written loops go into such functions:
// Eigen code stays on the baseline, since inline templates compiled with
// different flags in two files would be merged by the linker at random.
#ifndef MOTIONDB_CORE_BASE_SIMD_H_
#define MOTIONDB_CORE_BASE_SIMD_H_

#if defined(__x86_64__) && defined(__GNUC__) && !defined(MOTIONDB_NO_AVX2)
#define MOTIONDB_HAVE_AVX2 1
// No "fma": fused multiply-adds would change the rounding of double
// distances, which must be bit-identical on both paths.
#define MOTIONDB_TARGET_AVX2 __attribute__((target("avx2")))
#endif

// For helpers of a MOTIONDB_TARGET_AVX2 function that must be compiled
// inside it (a call to a separate function would run baseline code).
#if defined(__GNUC__)
#define MOTIONDB_ALWAYS_INLINE __attribute__((always_inline))
#else
#define MOTIONDB_ALWAYS_INLINE
#endif

namespace motiondb {

// True when the CPU has AVX2 (and the build has the AVX2 copies) and the
// environment does not say MOTIONDB_SIMD=portable. The environment and
// the CPU are read once, at the first call; thread-safe.
bool UseAvx2();

// "avx2" or "portable": the path UseAvx2() selects.
const char* SimdPath();

}  // namespace motiondb

#endif  // MOTIONDB_CORE_BASE_SIMD_H_
