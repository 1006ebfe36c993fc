// Output shared by the client commands that show stored motions (list,
// info) and by query's table.
#ifndef MOTIONDB_CLIENTS_CLI_MOTION_SUMMARY_H_
#define MOTIONDB_CLIENTS_CLI_MOTION_SUMMARY_H_

#include <string>

#include "clients/cli/json_output.h"
#include "motiondb.pb.h"

namespace motiondb {
namespace cli {

// ListMotions entries carry counts but no segment or point lists.
int SegmentCount(const v1::MotionInfo& m);
int PointCount(const v1::MotionInfo& m);

// The `list --json` object of one motion; with `detail` (info --json) also
// point_names, body_parts and segment_list. A key whose field `m` does not
// carry (source_format, content_hash, the network's basis, centers,
// oscillators and satellites) is left out rather than printed empty.
Json MotionSummaryJson(const v1::MotionInfo& m, bool detail);

// Left-aligns `s` in a column of `width` (one space after a longer `s`).
std::string Pad(const std::string& s, size_t width);

}  // namespace cli
}  // namespace motiondb

#endif  // MOTIONDB_CLIENTS_CLI_MOTION_SUMMARY_H_
