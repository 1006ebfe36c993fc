#include "core/io/motion_io.h"

#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "core/io/asf_amc_reader.h"
#include "core/io/body_part_map.h"
#include "core/io/bvh_reader.h"
#include "core/io/c3d_reader.h"
#include "core/io/csv_reader.h"
#include "core/io/trc_reader.h"
#include "core/base/text.h"

namespace motiondb {

namespace {

// Every format name the contract knows.
bool IsKnownFormat(const std::string& format) {
  return format == "bvh" || format == "amc" || format == "c3d" ||
         format == "trc" || format == "csv";
}

// Resolves options.format ("auto" = by `source_name`'s extension) into one
// of IsKnownFormat's names, or returns InvalidArgument naming the source.
Status ResolveFormat(const std::string& source_name, const std::string& option,
                     std::string* format) {
  std::string f = ToLower(option);
  if (f.empty() || f == "auto") {
    const std::string ext = LowerExtension(source_name);
    f = ext == "asf" ? "amc" : ext == "tsv" ? "csv" : ext;
    if (!IsKnownFormat(f)) {
      return Status::InvalidArgument(
          source_name + ": cannot tell the motion format from the " +
          (ext.empty() ? std::string("missing extension")
                       : "extension '." + ext + "'") +
          " (known: .bvh, .amc, .asf, .c3d, .trc, .csv, .tsv); pass a "
          "format");
    }
  } else if (!IsKnownFormat(f)) {
    return Status::InvalidArgument(source_name + ": unknown format '" + option +
                                   "' (known: auto, bvh, amc, c3d, trc, csv)");
  }
  *format = f;
  return Status::OK();
}

Status ParseResolved(const std::string& bytes, const std::string& source_name,
                     const std::string& format, const ReadOptions& options,
                     Motion* motion, Eigen::MatrixXf* residuals = nullptr) {
  if (residuals != nullptr) residuals->resize(0, 0);
  if (!std::isfinite(options.fps) || options.fps < 0.0) {
    return Status::InvalidArgument(source_name +
                                   ": fps must be finite and >= 0");
  }
  Motion m;
  if (format == "bvh") {
    MOTIONDB_RETURN_IF_ERROR(bvh::ReadBvh(bytes, source_name, options, &m));
  } else if (format == "amc") {
    if (asf::LooksLikeAsf(bytes)) {
      MOTIONDB_RETURN_IF_ERROR(
          asf::ReadAsfRestPose(bytes, source_name, options, &m));
    } else if (options.asf_text.empty()) {
      return Status::InvalidArgument(
          source_name +
          ": an AMC motion needs its ASF skeleton (ReadOptions::asf_text; "
          "--asf or the subject's .asf next to the file)");
    } else {
      const std::string asf_name = options.asf_path.empty()
                                       ? std::string("skeleton.asf")
                                       : options.asf_path;
      MOTIONDB_RETURN_IF_ERROR(asf::ReadAsfAmc(
          bytes, source_name, options.asf_text, asf_name, options, &m));
    }
  } else if (format == "c3d") {
    MOTIONDB_RETURN_IF_ERROR(
        c3d::ReadC3d(bytes, source_name, options, &m, residuals));
  } else if (format == "trc") {
    MOTIONDB_RETURN_IF_ERROR(trc::ReadTrc(bytes, source_name, options, &m));
  } else {  // "csv" (CSV and TSV tables)
    MOTIONDB_RETURN_IF_ERROR(csv::ReadCsv(bytes, source_name, options, &m));
  }
  if (options.fps > 0.0) m.fps = options.fps;
  if (!options.body_part_map_text.empty()) {
    BodyPartMap map;
    MOTIONDB_RETURN_IF_ERROR(ParseBodyPartMap(
        options.body_part_map_text,
        options.body_part_map_path.empty() ? std::string("body-part map")
                                           : options.body_part_map_path,
        &map));
    ApplyBodyPartMap(map, &m);
  }
  const std::string base = BaseName(source_name);
  m.name = Stem(base);
  m.source_file = base;
  *motion = std::move(m);
  return Status::OK();
}

// Appends `value` in the shortest form that parses back to the same double.
void AppendDouble(double value, std::string* out) {
  char buf[32];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), value);
  if (ec == std::errc()) out->append(buf, ptr);
}

// One CSV cell per RFC 4180: quoted only when it has to be.
void AppendCsvCell(std::string_view cell, std::string* out) {
  if (cell.find_first_of(",\"\r\n") == std::string_view::npos) {
    out->append(cell);
    return;
  }
  out->push_back('"');
  for (char c : cell) {
    if (c == '"') out->push_back('"');
    out->push_back(c);
  }
  out->push_back('"');
}

class File {
 public:
  explicit File(std::FILE* f) : f_(f) {}
  ~File() {
    if (f_ != nullptr) std::fclose(f_);
  }
  File(const File&) = delete;
  File& operator=(const File&) = delete;

  std::FILE* get() const { return f_; }
  // Closes and returns fclose's result (0 on success).
  int Close() {
    const int rc = std::fclose(f_);
    f_ = nullptr;
    return rc;
  }

 private:
  std::FILE* f_;
};

Status ErrnoError(const std::string& path, const char* what, int err) {
  return Status::IOError(path + ": " + what + ": " + std::strerror(err));
}

// The skeleton of `amc_path` (see ReadOptions::asf_path): in the AMC's
// folder, the .asf whose stem is the longest prefix of the AMC's stem that
// ends at a '_' (or is all of it); else the only .asf there.
Status FindAsfFor(const std::string& amc_path, std::string* asf_path) {
  const size_t slash = amc_path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? std::string(".")
                          : slash == 0               ? std::string("/")
                                       : amc_path.substr(0, slash);
  const std::string prefix = slash == std::string::npos
                                 ? std::string()
                                 : amc_path.substr(0, slash + 1);
  const std::string stem = ToLower(Stem(BaseName(amc_path)));
  std::vector<std::string> asfs;
  DIR* d = opendir(dir.c_str());
  if (d == nullptr) return ErrnoError(dir, "cannot list", errno);
  while (const dirent* e = readdir(d)) {
    const std::string name = e->d_name;
    if (LowerExtension(name) == "asf") asfs.push_back(name);
  }
  closedir(d);
  std::sort(asfs.begin(), asfs.end());
  std::string best;
  for (const std::string& name : asfs) {
    const std::string s = ToLower(Stem(name));
    const bool matches = s == stem || (stem.size() > s.size() &&
                                       stem.compare(0, s.size(), s) == 0 &&
                                       stem[s.size()] == '_');
    if (matches && s.size() > Stem(best).size()) best = name;
  }
  if (best.empty() && asfs.size() == 1) best = asfs[0];
  if (best.empty()) {
    return Status::InvalidArgument(
        amc_path + ": no ASF skeleton found for this AMC (" +
        (asfs.empty() ? std::string("no .asf in ") + dir
                      : std::to_string(asfs.size()) + " .asf files in " + dir +
                            ", none named after the AMC's subject") +
        "); name one with --asf");
  }
  *asf_path = prefix + best;
  return Status::OK();
}

// The writers' shared precondition: x, y, z columns for every name and a
// finite rate above 0.
Status CheckPositionsToWrite(const std::string& path,
                             const std::vector<std::string>& point_names,
                             double fps, const Eigen::MatrixXd& positions) {
  const Eigen::Index points = static_cast<Eigen::Index>(point_names.size());
  if (positions.cols() != 3 * points) {
    return Status::InvalidArgument(
        path + ": positions have " + std::to_string(positions.cols()) +
        " columns, expected 3 x " + std::to_string(points) + " points");
  }
  if (!(fps > 0.0) || !std::isfinite(fps)) {
    return Status::InvalidArgument(path + ": fps must be > 0");
  }
  return Status::OK();
}

// ReadMotionFile, and the C3D residuals when `residuals` is not null.
Status ReadFile(const std::string& path, const ReadOptions& options,
                Motion* motion, Eigen::MatrixXf* residuals) {
  std::string format;
  MOTIONDB_RETURN_IF_ERROR(ResolveFormat(path, options.format, &format));
  if (!options.body_part_map_path.empty() &&
      options.body_part_map_text.empty()) {
    ReadOptions with_map = options;
    MOTIONDB_RETURN_IF_ERROR(
        ReadFileBytes(options.body_part_map_path, &with_map.body_part_map_text));
    if (with_map.body_part_map_text.empty()) {
      return Status::InvalidArgument(options.body_part_map_path +
                                     ": body-part map file is empty");
    }
    return ReadFile(path, with_map, motion, residuals);
  }
  std::string bytes;
  MOTIONDB_RETURN_IF_ERROR(ReadFileBytes(path, &bytes));
  if (format == "amc" && options.asf_text.empty() &&
      !asf::LooksLikeAsf(bytes)) {
    ReadOptions with_asf = options;
    if (with_asf.asf_path.empty()) {
      MOTIONDB_RETURN_IF_ERROR(FindAsfFor(path, &with_asf.asf_path));
    }
    MOTIONDB_RETURN_IF_ERROR(
        ReadFileBytes(with_asf.asf_path, &with_asf.asf_text));
    return ParseResolved(bytes, path, format, with_asf, motion, residuals);
  }
  return ParseResolved(bytes, path, format, options, motion, residuals);
}

}  // namespace

Status ReadMotionFile(const std::string& path, const ReadOptions& options,
                      Motion* motion) {
  return ReadFile(path, options, motion, nullptr);
}

Status ReadMotionFileWithResiduals(const std::string& path,
                                   const ReadOptions& options, Motion* motion,
                                   Eigen::MatrixXf* residuals) {
  return ReadFile(path, options, motion, residuals);
}

Status FindAsfForAmc(const std::string& amc_path, std::string* asf_path) {
  return FindAsfFor(amc_path, asf_path);
}

Status ParseMotion(const std::string& bytes, const std::string& source_name,
                   const ReadOptions& options, Motion* motion) {
  std::string format;
  MOTIONDB_RETURN_IF_ERROR(ResolveFormat(source_name, options.format, &format));
  return ParseResolved(bytes, source_name, format, options, motion);
}

Status WritePositionsCsv(const std::string& path,
                         const std::vector<std::string>& point_names,
                         double fps, const Eigen::MatrixXd& positions) {
  MOTIONDB_RETURN_IF_ERROR(
      CheckPositionsToWrite(path, point_names, fps, positions));
  File file(std::fopen(path.c_str(), "wb"));
  if (file.get() == nullptr) return ErrnoError(path, "cannot create", errno);

  constexpr size_t kFlushBytes = 1 << 16;
  std::string buf;
  buf.reserve(kFlushBytes + 4096);
  auto flush = [&]() {
    if (!buf.empty() &&
        std::fwrite(buf.data(), 1, buf.size(), file.get()) != buf.size()) {
      return false;
    }
    buf.clear();
    return true;
  };

  buf.append("frame,time_s");
  static constexpr const char* kAxes[3] = {"_x", "_y", "_z"};
  for (const std::string& name : point_names) {
    for (const char* axis : kAxes) {
      buf.push_back(',');
      AppendCsvCell(name + axis, &buf);
    }
  }
  buf.push_back('\n');
  for (Eigen::Index f = 0; f < positions.rows(); ++f) {
    buf.append(std::to_string(f));
    buf.push_back(',');
    AppendDouble(static_cast<double>(f) / fps, &buf);
    for (Eigen::Index c = 0; c < positions.cols(); ++c) {
      buf.push_back(',');
      const double v = positions(f, c);
      if (!std::isnan(v)) AppendDouble(v, &buf);
    }
    buf.push_back('\n');
    if (buf.size() >= kFlushBytes && !flush()) {
      return ErrnoError(path, "write failed", errno);
    }
  }
  if (!flush()) return ErrnoError(path, "write failed", errno);
  if (file.Close() != 0) return ErrnoError(path, "close failed", errno);
  return Status::OK();
}

Status WritePositionsTrc(const std::string& path,
                         const std::vector<std::string>& point_names,
                         double fps, const Eigen::MatrixXd& positions) {
  MOTIONDB_RETURN_IF_ERROR(
      CheckPositionsToWrite(path, point_names, fps, positions));
  const std::string text =
      trc::FormatTrc(BaseName(path), point_names, fps, positions);
  File file(std::fopen(path.c_str(), "wb"));
  if (file.get() == nullptr) return ErrnoError(path, "cannot create", errno);
  if (std::fwrite(text.data(), 1, text.size(), file.get()) != text.size()) {
    return ErrnoError(path, "write failed", errno);
  }
  if (file.Close() != 0) return ErrnoError(path, "close failed", errno);
  return Status::OK();
}

Status ReadFileBytes(const std::string& path, std::string* bytes) {
  File file(std::fopen(path.c_str(), "rb"));
  if (file.get() == nullptr) return ErrnoError(path, "cannot open", errno);
  struct stat st;
  if (fstat(fileno(file.get()), &st) != 0) {
    return ErrnoError(path, "cannot stat", errno);
  }
  if (S_ISDIR(st.st_mode)) {
    return Status::IOError(path + ": is a directory");
  }
  std::string out;
  if (S_ISREG(st.st_mode) && st.st_size > 0) {
    out.reserve(static_cast<size_t>(st.st_size));
  }
  char chunk[1 << 16];
  while (true) {
    const size_t n = std::fread(chunk, 1, sizeof(chunk), file.get());
    out.append(chunk, n);
    if (n < sizeof(chunk)) {
      if (std::ferror(file.get())) {
        return ErrnoError(path, "read failed", errno);
      }
      break;
    }
  }
  *bytes = std::move(out);
  return Status::OK();
}

}  // namespace motiondb
