#include "clients/cli/motion_summary.h"

#include <algorithm>
#include <utility>

#include "core/base/motion.h"

namespace motiondb {
namespace cli {

namespace {

Json SegmentListJson(const v1::MotionInfo& m) {
  Json list = Json::array();
  for (const v1::SegmentInfo& s : m.segments()) {
    Json seg;
    seg["index"] = s.index();
    seg["start"] = s.start();
    seg["end"] = s.end();
    seg["start_s"] = s.start_s();
    seg["end_s"] = s.end_s();
    seg["oscillators"] = s.oscillators();
    seg["satellites"] = s.satellites();
    seg["frequencies_hz"] = Json::array();
    for (double f : s.frequencies_hz()) seg["frequencies_hz"].push_back(f);
    seg["relative_error"] = s.relative_error();
    seg["rmse_mm"] = s.rmse_mm();
    seg["mpjpe_mm"] = s.mpjpe_mm();
    list.push_back(std::move(seg));
  }
  return list;
}

Json BodyPartsJson(const v1::MotionInfo& m) {
  Json parts = Json::object();
  for (int p = 0; p < kNumBodyParts; ++p) {
    Json names = Json::array();
    auto it = m.body_parts().find(BodyPartName(p));
    if (it != m.body_parts().end()) {
      for (const std::string& n : it->second.names()) names.push_back(n);
    }
    parts[BodyPartName(p)] = std::move(names);
  }
  return parts;
}

}  // namespace

int SegmentCount(const v1::MotionInfo& m) {
  return std::max(m.segment_count(), m.segments_size());
}

int PointCount(const v1::MotionInfo& m) {
  return std::max(m.point_count(), m.point_names_size());
}

Json MotionSummaryJson(const v1::MotionInfo& m, bool detail) {
  Json out;
  out["name"] = m.name();
  out["label"] = m.label();
  out["source_file"] = m.source_file();
  // Unset (an older server's list rows, an unknown hash) is left out.
  if (!m.source_format().empty()) out["source_format"] = m.source_format();
  if (!m.content_hash().empty()) out["content_hash"] = m.content_hash();
  out["fps"] = m.fps();
  out["frames"] = m.frames();
  out["duration_s"] = m.fps() > 0 ? m.frames() / m.fps() : 0.0;
  out["points"] = PointCount(m);
  if (!m.basis().empty()) {
    out["basis"] = m.basis();
    if (!m.centers().empty()) out["centers"] = m.centers();
    out["oscillators"] = m.oscillators();
    out["satellites"] = m.satellites();
  }
  out["segments"] = SegmentCount(m);
  out["relative_error"] = m.relative_error();
  out["mpjpe_mm"] = m.mpjpe_mm();
  out["created_unix"] = m.created_unix();
  out["segmentation"] = m.segmentation();
  out["has_source"] = m.has_source();
  if (detail) {
    Json names = Json::array();
    for (const std::string& n : m.point_names()) names.push_back(n);
    out["point_names"] = std::move(names);
    out["body_parts"] = BodyPartsJson(m);
    out["segment_list"] = SegmentListJson(m);
  }
  return out;
}

std::string Pad(const std::string& s, size_t width) {
  return s.size() >= width ? s + " " : s + std::string(width - s.size(), ' ');
}

}  // namespace cli
}  // namespace motiondb
