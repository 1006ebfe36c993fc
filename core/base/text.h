// ASCII string and path-name helpers shared by every layer (file formats,
// request names and CLI paths are ASCII by contract).
#ifndef MOTIONDB_CORE_BASE_TEXT_H_
#define MOTIONDB_CORE_BASE_TEXT_H_

#include <string>
#include <string_view>

namespace motiondb {

// Space, tab, CR, LF, FF or VT.
bool IsSpace(char c);
char AsciiLower(char c);
std::string ToLower(std::string_view s);
bool EqualsIgnoreCase(std::string_view a, std::string_view b);
bool StartsWithIgnoreCase(std::string_view s, std::string_view prefix);
// `s` without leading/trailing IsSpace characters.
std::string_view Trim(std::string_view s);

// The last component of a '/' or '\\' separated path ("a\\b/c.bvh" ->
// "c.bvh"): uploads may carry Windows paths.
std::string BaseName(const std::string& path);
// "131_01.bvh" -> "131_01"; a leading dot is not an extension.
std::string Stem(const std::string& base_name);
// Lower-case extension of the last component, without the dot ("" if none):
// "dir/A.BVH" -> "bvh", ".hidden" -> "".
std::string LowerExtension(const std::string& path);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_BASE_TEXT_H_
