#include "clients/cli/motion_names.h"

#include <filesystem>
#include <map>

#include "core/base/text.h"

namespace motiondb {
namespace cli {

namespace {

namespace fs = std::filesystem;

// The extension of the last component as written, without the dot ("" if
// none; a leading dot is not an extension, as in Stem).
std::string Extension(const std::string& path) {
  const std::string base = BaseName(path);
  const size_t dot = base.rfind('.');
  return dot == std::string::npos || dot == 0 ? std::string()
                                              : base.substr(dot + 1);
}

// `file`'s path below `root` without its extension, '/' between folders.
Status PathBelowRoot(const IngestFile& file, std::string* name) {
  const fs::path path = fs::path(file.path).lexically_normal();
  fs::path root = fs::path(file.root).lexically_normal();
  if (!root.has_filename() && root.has_relative_path()) {
    root = root.parent_path();  // "data/" -> "data"
  }
  const fs::path rel = path.lexically_relative(root);
  if (rel.empty() || *rel.begin() == ".." || rel.filename().empty() ||
      rel == ".") {
    return Status::InvalidArgument("--names path: " + file.path +
                                   " is not below " + file.root);
  }
  const std::string folder = rel.parent_path().generic_string();
  const std::string stem = Stem(rel.filename().string());
  *name = folder.empty() ? stem : folder + "/" + stem;
  return Status::OK();
}

}  // namespace

bool ParseNameMode(const std::string& text, NameMode* mode) {
  if (text == "stem") {
    *mode = NameMode::kStem;
  } else if (text == "path") {
    *mode = NameMode::kPath;
  } else {
    return false;
  }
  return true;
}

Status MotionNamesFor(const std::vector<IngestFile>& files, NameMode mode,
                      std::vector<std::string>* names) {
  names->assign(files.size(), std::string());
  for (size_t i = 0; i < files.size(); ++i) {
    std::string& name = (*names)[i];
    if (mode == NameMode::kStem || files[i].root.empty()) {
      name = Stem(BaseName(files[i].path));
    } else {
      MOTIONDB_RETURN_IF_ERROR(PathBelowRoot(files[i], &name));
    }
  }
  if (mode == NameMode::kStem) return Status::OK();
  std::map<std::string, int> uses;
  for (const std::string& name : *names) ++uses[name];
  for (size_t i = 0; i < files.size(); ++i) {
    const std::string ext = Extension(files[i].path);
    if (uses[(*names)[i]] > 1 && !ext.empty()) (*names)[i] += "." + ext;
  }
  std::map<std::string, size_t> first;  // name -> index of its first file
  for (size_t i = 0; i < files.size(); ++i) {
    const auto [at, added] = first.emplace((*names)[i], i);
    if (added) continue;
    return Status::InvalidArgument(
        "--names path: " + files[at->second].path + " and " + files[i].path +
        " would both be named '" + (*names)[i] +
        "'; ingest the folder that holds both, or each file with --name");
  }
  return Status::OK();
}

}  // namespace cli
}  // namespace motiondb
