// The C3D parameter section: records, groups and typed parameter values.
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/io/c3d_internal.h"
#include "core/io/c3d_reader.h"

namespace motiondb {
namespace c3d {
namespace internal {

namespace {

struct RawParam {
  int group_id;
  Parameter p;
};

// Reads type, dimensions and data of parameter `name` (record at `pos`,
// its type byte at `q`) into *rp. Returns what is wrong, or "".
std::string ReadParameterBody(std::string_view bytes, size_t pos, size_t q,
                              const std::string& name, RawParam* rp) {
  const size_t end = bytes.size();
  if (q + 2 > end) {
    return "parameter " + name + " runs past the end of the file";
  }
  rp->p.name = name;
  rp->p.offset = pos;
  rp->p.type = static_cast<int8_t>(bytes[q]);
  const int ndims = static_cast<unsigned char>(bytes[q + 1]);
  q += 2;
  if (rp->p.type != -1 && rp->p.type != 1 && rp->p.type != 2 &&
      rp->p.type != 4) {
    return "parameter " + name + " has unknown data type " +
           std::to_string(rp->p.type);
  }
  if (q + static_cast<size_t>(ndims) > end) {
    return "parameter " + name +
           " dimensions run past the end of "
           "the file";
  }
  uint64_t count = 1;
  for (int d = 0; d < ndims; ++d) {
    const int dim = static_cast<unsigned char>(bytes[q + d]);
    rp->p.dims.push_back(dim);
    count *= static_cast<uint64_t>(dim);
  }
  q += static_cast<size_t>(ndims);
  const uint64_t size =
      count * static_cast<uint64_t>(rp->p.type < 0 ? 1 : rp->p.type);
  if (size > end - q) {
    return "parameter " + name +
           " data runs past the end of the "
           "file";
  }
  rp->p.data = std::string(bytes.substr(q, static_cast<size_t>(size)));
  return "";
}

// Number of values in a parameter.
size_t ValueCount(const Parameter& p) {
  const size_t width = p.type < 0 ? 1 : static_cast<size_t>(p.type);
  return p.data.size() / width;
}

// Value i of a numeric parameter as a double (int16 as signed).
bool NumberAt(const Parameter& p, size_t i, Processor proc, double* v) {
  if (i >= ValueCount(p)) return false;
  const unsigned char* d =
      reinterpret_cast<const unsigned char*>(p.data.data());
  switch (p.type) {
    case 1:
      *v = d[i];
      return true;
    case 2:
      *v = DecodeInt16(d + 2 * i, proc);
      return true;
    case 4:
      *v = DecodeFloat(d + 4 * i, proc);
      return std::isfinite(*v);
    default:
      return false;
  }
}

}  // namespace

std::string Upper(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  }
  return out;
}

void ParseParameters(std::string_view bytes, size_t section, C3dData* out) {
  std::map<int, std::string> groups;
  std::vector<RawParam> raw;
  size_t pos = section + 4;
  const size_t end = bytes.size();
  auto warn = [&](size_t at, const std::string& what) {
    out->parameter_warning = "byte " + std::to_string(at) + ": " + what +
                             "; parameters from there on are ignored";
  };
  const Processor proc = out->processor;
  while (true) {
    if (pos + 2 > end) {
      warn(pos, "parameter section runs past the end of the file");
      break;
    }
    const int8_t name_len = static_cast<int8_t>(bytes[pos]);
    const int8_t id = static_cast<int8_t>(bytes[pos + 1]);
    if (name_len == 0) break;  // the normal end marker
    if (id == 0) {
      warn(pos, "record with group id 0");
      break;
    }
    const size_t len = static_cast<size_t>(name_len < 0 ? -name_len : name_len);
    const size_t link_at = pos + 2 + len;
    if (link_at + 2 > end) {
      warn(pos, "record name runs past the end of the file");
      break;
    }
    const std::string name = Upper(bytes.substr(pos + 2, len));
    const int16_t link = DecodeInt16(U8(bytes, link_at), proc);
    if (id < 0) {
      groups[-id] = name;
    } else {
      RawParam rp;
      rp.group_id = id;
      const std::string what =
          ReadParameterBody(bytes, pos, link_at + 2, name, &rp);
      if (!what.empty()) {
        warn(pos, what);
        break;
      }
      raw.push_back(std::move(rp));
    }
    if (link == 0) break;  // last record
    if (link < 0) {
      warn(link_at,
           "record link " + std::to_string(link) + " points backwards");
      break;
    }
    pos = link_at + static_cast<size_t>(link);
  }
  for (RawParam& rp : raw) {
    auto it = groups.find(rp.group_id);
    rp.p.group =
        it == groups.end() ? "GROUP" + std::to_string(rp.group_id) : it->second;
    out->parameters.push_back(std::move(rp.p));
  }
}

bool CountParam(const C3dData& c, std::string_view group, std::string_view name,
                int64_t* value) {
  const Parameter* p = c.Find(group, name);
  double v = 0.0;
  if (p == nullptr || !NumberAt(*p, 0, c.processor, &v)) return false;
  if (p->type == 2 && v < 0) v += 65536.0;
  if (!(v >= 0.0) || v > 1e12) return false;
  *value = static_cast<int64_t>(std::llround(v));
  return true;
}

bool FloatParam(const C3dData& c, std::string_view group, std::string_view name,
                double* value) {
  const Parameter* p = c.Find(group, name);
  return p != nullptr && NumberAt(*p, 0, c.processor, value);
}

std::vector<std::string> Strings(const Parameter& p) {
  std::vector<std::string> out;
  if (p.type != -1) return out;
  const size_t len =
      p.dims.empty() ? p.data.size() : static_cast<size_t>(p.dims[0]);
  if (len == 0) return out;
  for (size_t at = 0; at + len <= p.data.size(); at += len) {
    std::string s = p.data.substr(at, len);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
    size_t start = 0;
    while (start < s.size() && s[start] == ' ') ++start;
    out.push_back(s.substr(start));
  }
  return out;
}

}  // namespace internal

const Parameter* C3dData::Find(std::string_view group,
                               std::string_view name) const {
  for (const Parameter& p : parameters) {
    if (p.group == group && p.name == name) return &p;
  }
  return nullptr;
}

}  // namespace c3d
}  // namespace motiondb
