// Pieces of the C3D reader shared by c3d_reader.cc and c3d_parameters.cc
// (byte decoding and the parameter section); not part of the public API.
#ifndef MOTIONDB_CORE_IO_C3D_INTERNAL_H_
#define MOTIONDB_CORE_IO_C3D_INTERNAL_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/io/c3d_reader.h"

namespace motiondb {
namespace c3d {
namespace internal {

inline const unsigned char* U8(std::string_view bytes, size_t offset) {
  return reinterpret_cast<const unsigned char*>(bytes.data()) + offset;
}

// Reads the little/big-endian int16 at p.
inline int16_t DecodeInt16(const unsigned char* p, Processor processor) {
  const uint16_t v = processor == Processor::kMips
                         ? static_cast<uint16_t>((p[0] << 8) | p[1])
                         : static_cast<uint16_t>(p[0] | (p[1] << 8));
  return static_cast<int16_t>(v);
}

inline uint16_t DecodeUint16(const unsigned char* p, Processor processor) {
  return static_cast<uint16_t>(DecodeInt16(p, processor));
}

// ASCII upper case.
std::string Upper(std::string_view s);

// Reads every group and parameter of the section starting at byte
// `section` into out->parameters (out->processor must be set). A broken
// record ends the section and sets out->parameter_warning.
void ParseParameters(std::string_view bytes, size_t section, C3dData* out);

// A count stored as int16 (values above 32767 wrap negative: read them as
// unsigned), byte or float. Returns false when missing or not a count.
bool CountParam(const C3dData& c, std::string_view group, std::string_view name,
                int64_t* value);

// The first value of a numeric parameter; false when missing or not finite.
bool FloatParam(const C3dData& c, std::string_view group, std::string_view name,
                double* value);

// The strings of a char parameter: dims[0] is the string length, the
// product of the other dims the count. Trailing spaces/NULs trimmed.
std::vector<std::string> Strings(const Parameter& p);

}  // namespace internal
}  // namespace c3d
}  // namespace motiondb

#endif  // MOTIONDB_CORE_IO_C3D_INTERNAL_H_
