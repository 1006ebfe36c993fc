// C3D (binary marker data, c3d.org): header, parameter section and 3D point
// frames. Internal to core; other layers go through core/io/motion_io.h.
//
// What is read: the 512-byte header, every group/parameter of the
// parameter section, and the 3D points of every frame (analog samples are
// skipped). Byte order and float format follow the processor byte of the
// parameter section: 84 Intel (little-endian IEEE), 85 DEC (little-endian
// integers, VAX F floats), 86 SGI/MIPS (big-endian IEEE).
//
// Resolution rules and fallbacks (each documented where it is applied):
//  * storage: POINT:SCALE < 0 means float coordinates, else int16 times
//    |scale| (header scale when the parameter is missing).
//  * point count, analog samples per frame and storage type are taken from
//    the header and cross-checked with POINT:USED, ANALOG:USED x
//    (ANALOG:RATE / POINT:RATE) and the file size: the first candidate
//    whose frames end in the file's last 512-byte block wins (then the
//    first that fits at all). Files too short for any candidate are an
//    error naming the byte offsets.
//  * frames: header last - first + 1; POINT:FRAMES when larger and the
//    file holds that many frames (headers saturate at 65535). A file too
//    short for every candidate layout is truncated: its complete frames
//    are read in the preferred layout, with a warning (as ezc3d does).
//  * data start: header word 9, else POINT:DATA_START.
//  * rate: POINT:RATE, else the header rate.
//  * units: POINT:UNITS (mm, cm, m and truncations such as "mete", in);
//    when missing or unknown, metres if the bounding box of every valid
//    coordinate of the capture is under 20 units wide, else millimetres.
//  * a residual word < 0 (bit 15 set; float files may store it as 65535)
//    marks a missing sample (NaN), and so does a coordinate of magnitude
//    >= 1e8 (a gap sentinel). When every sample of a file is so marked but
//    non-zero coordinates are present (SIMI exports), the residuals are
//    ignored and exact (0,0,0) marks a gap; when nothing is left at all,
//    the file is an error. The residual of every valid sample is kept as
//    stored (C3dData::residuals).
//  * points listed in POINT:ANGLES/FORCES/MOMENTS/POWERS/SCALARS/REACTIONS
//    (or a group named in POINT:TYPE_GROUPS) are PlugInGait model outputs,
//    not positions, and are dropped.
//  * a parameter section that ends in a broken record (a name or data that
//    runs past the file, or a link that points backwards) keeps the
//    parameters read before it; no parameter section at all (PhaseSpace)
//    leaves the header to describe the data, labels "point1".."pointN".
#ifndef MOTIONDB_CORE_IO_C3D_READER_H_
#define MOTIONDB_CORE_IO_C3D_READER_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "core/base/status.h"

namespace motiondb {
namespace c3d {

enum class Processor : uint8_t { kIntel = 84, kDec = 85, kMips = 86 };

struct Parameter {
  std::string group;  // upper case
  std::string name;   // upper case
  int type = 0;       // -1 char, 1 byte, 2 int16, 4 float
  std::vector<int> dims;
  std::string data;   // raw bytes, file byte order
  size_t offset = 0;  // byte offset of the record in the file
};

struct Header {
  int parameter_block = 0;  // 1-based 512-byte block
  int points = 0;
  int analog_per_frame = 0;  // all analog samples of one 3D frame
  int first_frame = 0;
  int last_frame = 0;
  double scale = 0.0;
  int data_start = 0;  // 1-based block
  int analog_samples_per_frame = 0;
  double rate = 0.0;
};

struct C3dData {
  Processor processor = Processor::kIntel;
  Header header;
  std::vector<Parameter> parameters;
  // Empty unless the parameter section ended in a broken record: what was
  // wrong and where ("byte 5781: ...").
  std::string parameter_warning;

  // Resolved layout.
  int points = 0;
  int frames = 0;
  int analog_per_frame = 0;
  bool float_storage = false;
  double scale = 1.0;               // int16 multiplier (|POINT:SCALE|)
  size_t data_offset = 0;           // byte offset of frame 0
  double rate = 0.0;                // Hz
  std::vector<std::string> labels;  // one per point, unique, non-empty
  std::string units;                // POINT:UNITS as written, trimmed
  double unit_scale_mm = 1.0;       // from units, or inferred
  bool residuals_ignored = false;   // every sample was flagged invalid
  int model_outputs_dropped = 0;    // angle/force/moment/power "points"
  // Empty unless the file ends before its last frame: what it claims and
  // how many complete frames were read.
  std::string truncation_warning;

  // frames x (3 * points), file units (not yet millimetres); NaN = missing.
  Eigen::MatrixXd positions;
  // frames x points: the residual word of every valid sample as stored
  // (int16 files: the word's value); NaN for missing samples, and for all
  // samples when residuals_ignored.
  Eigen::MatrixXf residuals;

  // The parameter GROUP:NAME, or nullptr.
  const Parameter* Find(std::string_view group, std::string_view name) const;
};

// Parses the bytes of a C3D file. Messages name the byte offset:
// "walk.c3d: byte 512: unknown processor type 0x00 (expected 84, 85 or 86)".
Status ParseC3d(std::string_view bytes, std::string_view source_name,
                C3dData* c3d);

// Decodes one 4-byte float in `processor`'s format.
float DecodeFloat(const unsigned char* p, Processor processor);

// Parse + units + body parts. Fills source_format ("c3d"), fps,
// point_names, point_parts, positions (mm) and warnings (truncation), and
// *residuals (C3dData::residuals) when it is not null.
// options.unit_scale_mm > 0 replaces the unit POINT:UNITS gives.
Status ReadC3d(std::string_view bytes, std::string_view source_name,
               const ReadOptions& options, Motion* motion,
               Eigen::MatrixXf* residuals = nullptr);

}  // namespace c3d
}  // namespace motiondb

#endif  // MOTIONDB_CORE_IO_C3D_READER_H_
