// libFuzzer target: BVH bytes through ParseMotion (parse + FK + body parts).
// Built by scripts/fuzz.sh only (clang, -fsanitize=fuzzer,address,undefined).
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/base/motion.h"
#include "core/io/motion_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  motiondb::ReadOptions options;
  options.format = "bvh";
  motiondb::Motion motion;
  (void)motiondb::ParseMotion(bytes, "fuzz.bvh", options, &motion);
  return 0;
}
