// Labelled clips of the shared data (catalog.csv `category`) and composite
// takes built from them, for the segmentation and sub-sequence benches
// (header-only: each *_bench.cc is its own executable).
#ifndef MOTIONDB_BENCH_LABELLED_CLIPS_H_
#define MOTIONDB_BENCH_LABELLED_CLIPS_H_

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "core/base/motion.h"
#include "core/base/motion_edit.h"
#include "core/io/motion_io.h"
#include "core/base/status.h"

namespace motiondb {
namespace bench {

// One CSV record with RFC 4180 quotes (no embedded newlines in catalog.csv).
inline std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        out.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

struct CatalogRow {
  std::string path, source, format, category;
};

// The rows of data_dir/catalog.csv; IOError when it cannot be read.
inline Status ReadCatalog(const std::string& data_dir, std::vector<CatalogRow>* rows) {
  std::ifstream in(data_dir + "/catalog.csv");
  if (!in) return Status::IOError(data_dir + "/catalog.csv not found (set MOTIONDB_DATA)");
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = SplitCsv(line);
  auto col = [&](const char* name) {
    return static_cast<size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const size_t c_path = col("path"), c_source = col("source"), c_format = col("format"),
               c_cat = col("category");
  rows->clear();
  while (std::getline(in, line)) {
    const std::vector<std::string> f = SplitCsv(line);
    if (f.size() <= std::max({c_path, c_source, c_format, c_cat})) continue;
    rows->push_back({f[c_path], f[c_source], f[c_format], f[c_cat]});
  }
  return Status::OK();
}

struct LabelledClip {
  std::string label;
  Motion motion;
};

// Every CMU ASF/AMC clip of the catalog with its category, all read with
// the skeleton `asf` (default subject 118's) so that any two can be joined:
// the angles are each subject's, the bone lengths one subject's.
inline Status LoadAmcClips(const std::string& data_dir, std::vector<LabelledClip>* clips,
                           const std::string& asf = "cmu_asfamc_terryum/118.asf") {
  std::vector<CatalogRow> rows;
  MOTIONDB_RETURN_IF_ERROR(ReadCatalog(data_dir, &rows));
  clips->clear();
  for (const CatalogRow& r : rows) {
    if (r.source != "cmu_asfamc_terryum" || r.format != "amc" || r.category.empty()) continue;
    ReadOptions options;
    options.asf_path = data_dir + "/" + asf;
    LabelledClip c;
    c.label = r.category;
    MOTIONDB_RETURN_IF_ERROR(ReadMotionFile(data_dir + "/" + r.path, options, &c.motion));
    c.motion.label = r.category;
    clips->push_back(std::move(c));
  }
  return Status::OK();
}

// splitmix64: the same draws on every platform.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t Next() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  int Below(int n) { return static_cast<int>(Next() % static_cast<uint64_t>(n)); }

 private:
  uint64_t state_;
};

struct CompositeTake {
  Motion motion;
  std::vector<int> boundaries;  // first frame of every span after the first
  // Per action span: [start, end) frames and the label.
  std::vector<std::pair<int, int>> spans;
  std::vector<std::string> labels;
  std::vector<std::string> clip_names;  // in order, repeats included
};

// A take of `spans` action spans whose labels differ from their
// neighbours'; each span performs its action `min_reps`..`max_reps` times
// (clips of that label drawn from `pool`, repeats allowed), the way long
// takes repeat an exercise. Clips are joined by ConcatenateMotions.
inline Status BuildComposite(const std::vector<const LabelledClip*>& pool, int spans,
                             int min_reps, int max_reps, double blend_s, Rng* rng,
                             CompositeTake* take) {
  std::map<std::string, std::vector<const LabelledClip*>> by_label;
  for (const LabelledClip* c : pool) by_label[c->label].push_back(c);
  if (by_label.size() < 2) return Status::InvalidArgument("composite: need two labels");
  std::vector<std::string> labels;
  for (const auto& [label, unused] : by_label) labels.push_back(label);
  std::vector<Motion> parts;
  std::vector<int> span_clips;
  *take = CompositeTake();
  std::string last;
  for (int s = 0; s < spans; ++s) {
    std::string label;
    do label = labels[rng->Below(static_cast<int>(labels.size()))];
    while (label == last);
    last = label;
    const int reps = min_reps + rng->Below(max_reps - min_reps + 1);
    const std::vector<const LabelledClip*>& of = by_label[label];
    for (int r = 0; r < reps; ++r) {
      const LabelledClip* c = of[rng->Below(static_cast<int>(of.size()))];
      parts.push_back(c->motion);
      take->clip_names.push_back(c->motion.name);
    }
    take->labels.push_back(label);
    span_clips.push_back(reps);
  }
  ConcatOptions options;
  options.blend_s = blend_s;
  std::vector<int> joins;
  MOTIONDB_RETURN_IF_ERROR(ConcatenateMotions(parts, options, &take->motion, &joins));
  int clip = 0, start = 0;
  for (int s = 0; s < spans; ++s) {
    clip += span_clips[s];
    const int end = clip < static_cast<int>(parts.size()) ? joins[clip - 1]
                                                          : take->motion.frames();
    take->spans.push_back({start, end});
    if (s > 0) take->boundaries.push_back(start);
    start = end;
  }
  take->motion.name = "composite";
  return Status::OK();
}

// Boundary F1: a predicted cut is a hit when it lies within `tolerance`
// frames of a true boundary not matched yet (nearest first).
struct BoundaryScore {
  double precision = 0, recall = 0, f1 = 0;
};
inline BoundaryScore ScoreBoundaries(const std::vector<int>& predicted,
                                     const std::vector<int>& truth, int tolerance) {
  std::vector<bool> used(predicted.size(), false);
  int hits = 0;
  for (int t : truth) {
    int best = -1;
    for (size_t i = 0; i < predicted.size(); ++i) {
      if (used[i] || std::abs(predicted[i] - t) > tolerance) continue;
      if (best < 0 || std::abs(predicted[i] - t) < std::abs(predicted[best] - t))
        best = static_cast<int>(i);
    }
    if (best >= 0) {
      used[best] = true;
      ++hits;
    }
  }
  BoundaryScore s;
  s.precision = predicted.empty() ? (truth.empty() ? 1.0 : 0.0)
                                  : static_cast<double>(hits) / predicted.size();
  s.recall = truth.empty() ? 1.0 : static_cast<double>(hits) / truth.size();
  s.f1 = s.precision + s.recall > 0 ? 2 * s.precision * s.recall / (s.precision + s.recall) : 0;
  return s;
}

}  // namespace bench
}  // namespace motiondb

#endif  // MOTIONDB_BENCH_LABELLED_CLIPS_H_
