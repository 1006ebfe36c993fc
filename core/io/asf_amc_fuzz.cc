// libFuzzer target: ASF/AMC through ParseMotion. An input with a NUL byte is
// ASF text before it and AMC text after it; an input without one is read
// as a bare ASF (its rest pose) and as an AMC of a small built-in skeleton.
// Built by scripts/fuzz.sh only (clang, -fsanitize=fuzzer,address,undefined).
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/base/motion.h"
#include "core/io/motion_io.h"

namespace {

constexpr char kSkeleton[] = R"(:version 1.10
:units
  mass 1.0
  length 0.45
  angle deg
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name lfemur
     direction 0.34202 -0.939693 0
     length 7.14567
     axis 0 0 20  XYZ
    dof rx ry rz
    limits (-160.0 20.0)
           (-70.0 70.0)
           (-60.0 70.0)
  end
  begin
     id 2
     name ltibia
     direction 0.34202 -0.939693 0
     length 8.13956
     axis 0 0 20   XYZ
    dof rx
    limits (-10.0 170.0)
  end
:hierarchy
  begin
    root lfemur
    lfemur ltibia
  end
)";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  motiondb::ReadOptions options;
  options.format = "amc";
  motiondb::Motion motion;
  const size_t nul = bytes.find('\0');
  if (nul != std::string::npos) {
    options.asf_text = bytes.substr(0, nul);
    (void)motiondb::ParseMotion(bytes.substr(nul + 1), "fuzz.amc", options,
                                &motion);
    return 0;
  }
  (void)motiondb::ParseMotion(bytes, "fuzz.asf", options, &motion);
  options.asf_text = kSkeleton;
  (void)motiondb::ParseMotion(bytes, "fuzz.amc", options, &motion);
  return 0;
}
