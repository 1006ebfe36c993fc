// libFuzzer target: the text marker formats, TRC and CSV/TSV, through
// ParseMotion (the first byte picks the format, the rest is the file).
// Built by scripts/fuzz.sh only (clang, -fsanitize=fuzzer,address,undefined).
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/base/motion.h"
#include "core/io/motion_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  motiondb::ReadOptions options;
  options.format = (data[0] & 1) != 0 ? "csv" : "trc";
  motiondb::Motion motion;
  (void)motiondb::ParseMotion(bytes, "fuzz." + options.format, options,
                              &motion);
  return 0;
}
