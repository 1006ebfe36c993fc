// libFuzzer target: body-part map files (core/io/body_part_map.h), parsed and
// applied to a few CMU/PlugInGait point names.
// Built by scripts/fuzz.sh only (clang, -fsanitize=fuzzer,address,undefined).
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/io/body_part_map.h"
#include "core/base/motion.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  motiondb::BodyPartMap map;
  if (!motiondb::ParseBodyPartMap(text, "fuzz.map", &map).ok()) return 0;
  motiondb::Motion motion;
  motion.point_names = {"Hips", "LeftForeArm", "RWRA", "ArmL:Marker1", "",
                        "lhumerus"};
  motiondb::AssignBodyParts(&motion);
  (void)motiondb::ApplyBodyPartMap(map, &motion);
  for (const std::string& name : motion.point_names) {
    for (const motiondb::BodyPartRule& rule : map.rules) {
      (void)motiondb::MatchesNamePattern(rule.pattern, name);
    }
  }
  return 0;
}
