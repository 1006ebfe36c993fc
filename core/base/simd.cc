#include "core/base/simd.h"

#include <cstdlib>
#include <cstring>

namespace motiondb {
namespace {

bool DetectAvx2() {
  const char* forced = std::getenv("MOTIONDB_SIMD");
  if (forced != nullptr && std::strcmp(forced, "portable") == 0) return false;
#ifdef MOTIONDB_HAVE_AVX2
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}

}  // namespace

bool UseAvx2() {
  static const bool use = DetectAvx2();
  return use;
}

const char* SimdPath() { return UseAvx2() ? "avx2" : "portable"; }

}  // namespace motiondb
