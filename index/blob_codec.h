// Exact, host-independent encodings of the catalog's blobs and texts
// (internal to index/).
//
// Formats:
//   point_names  TEXT, a JSON array of strings (any byte survives: '"', '\'
//                and control characters are escaped, other bytes are kept);
//   point_parts  BLOB, int32 little-endian per point;
//   frequencies  BLOB, float64 little-endian per oscillator;
//   weights      BLOB, int32 rows, int32 cols, then rows*cols float64 in
//                column-major (Eigen) order, all little-endian;
//   features     BLOB, float32 little-endian per dimension.
// REAL columns store NaN as NULL (SQLite has no NaN) and read NULL as NaN.
#ifndef MOTIONDB_INDEX_BLOB_CODEC_H_
#define MOTIONDB_INDEX_BLOB_CODEC_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/base/status.h"

namespace motiondb {

std::string EncodeDoubles(const std::vector<double>& v);
std::string EncodeFloats(const std::vector<float>& v);
std::string EncodeInts(const std::vector<int>& v);
std::string EncodeMatrix(const Eigen::MatrixXd& m);
// Corruption naming `what` when the blob's size does not fit the format.
Status DecodeDoubles(const std::string& b, const std::string& what, std::vector<double>* v);
Status DecodeFloats(const std::string& b, const std::string& what, std::vector<float>* v);
Status DecodeInts(const std::string& b, const std::string& what, std::vector<int>* v);
Status DecodeMatrix(const std::string& b, const std::string& what, Eigen::MatrixXd* m);

// Recorded positions (frames x coordinates, mm, NaN = missing) kept for
// re-segmenting, to kPositionQuantumMm: per coordinate the second
// difference of the quantised samples (missing ones skipped), zigzag
// varints, each coordinate an LZ4 block. InvalidArgument for an infinite
// value or one beyond +-1e12 mm.
constexpr double kPositionQuantumMm = 0.01;
Status EncodePositions(const Eigen::MatrixXd& positions, std::string* blob);
Status DecodePositions(const std::string& blob, const std::string& what,
                       Eigen::MatrixXd* positions);

// JSON array of strings. Bytes >= 0x80 pass through unchanged, so names in
// any encoding (UTF-8 or not) round-trip exactly.
std::string EncodeNames(const std::vector<std::string>& names);
// Parses what EncodeNames writes (and any JSON array of strings).
Status DecodeNames(const std::string& s, const std::string& what,
                   std::vector<std::string>* names);

}  // namespace motiondb

#endif  // MOTIONDB_INDEX_BLOB_CODEC_H_
