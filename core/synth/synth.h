// Synthetic motion capture: a seeded generator of BVH recordings of a
// simple humanoid doing one of a few built-in styles (walk, run, jump,
// wave, ...). It is the project's demo corpus and the source for scale
// benchmarks; nothing in it was recorded from a person.
//
// Files use CMU cgspeed joint names and channel layout (ROOT Hips with six
// channels, every other joint "Zrotation Yrotation Xrotation"), Y up, the
// subject facing +Z at heading 0, lengths in centimetres (a ~174 cm person
// whose leg is ~90 cm, so the BVH reader's unit inference reads them as
// centimetres). The floor is y = 0.
//
// Output depends only on the arguments: the same seed gives byte-identical
// text on every platform (the random source is our own, not <random>'s
// distributions).
#ifndef MOTIONDB_CORE_SYNTH_SYNTH_H_
#define MOTIONDB_CORE_SYNTH_SYNTH_H_

#include <cstdint>
#include <string>
#include <vector>

#include "core/base/status.h"

namespace motiondb {

struct SynthOptions {
  // Root of the corpus; created (with parents) when missing. Required.
  std::string out_dir;
  // Number of BVH files, >= 1.
  int count = 24;
  // Seed of everything random; the same seed gives the same corpus.
  uint64_t seed = 1;
  // Frame rate of every file, in [1, 1000].
  double fps = 60;
  // Each file's duration is drawn uniformly from [min_seconds, max_seconds]
  // (0 < min_seconds <= max_seconds <= 3600).
  double min_seconds = 4, max_seconds = 8;
  // Styles to cycle through, round robin; empty = SynthStyles() in order.
  // Unknown names are InvalidArgument.
  std::vector<std::string> styles;
};

struct SynthFile {
  std::string path;   // out_dir/<style>/<name>.bvh
  std::string name;   // "synth_walk_000": file name without extension
  std::string style;  // one of SynthStyles()
  double tempo_hz;    // cycles per second of the periodic movement
  double stride;      // see SynthStyleInfo::stride_is_metres
  int frames;
};

// Describes one built-in style and the ranges WriteSynthCorpus draws from.
struct SynthStyleInfo {
  std::string name;
  // Frequency of one full cycle (walk/run: a gait cycle, i.e. two steps;
  // wave: one back-and-forth of the hand; jump: one jump).
  double min_tempo_hz = 0, max_tempo_hz = 0;
  // For walk and run, stride is metres travelled per gait cycle (the root
  // advances at stride * tempo_hz m/s) and also scales the joint
  // amplitudes. For the other styles it is a dimensionless amplitude scale.
  bool stride_is_metres = false;
  double nominal_stride = 1.0;            // WriteSynthCorpus uses ±20%
  double min_stride = 0, max_stride = 0;  // accepted by GenerateSynthBvh
  std::string description;
};

// Names of the built-in styles, in a fixed order: "walk", "run", "jump",
// "wave", "squat", "kick", "punch", "jumping_jack".
const std::vector<std::string>& SynthStyles();

// Fills *info for `style`; InvalidArgument (listing the styles) if unknown.
Status GetSynthStyleInfo(const std::string& style, SynthStyleInfo* info);

// Writes options.count BVH files, round robin over the styles, to
// out_dir/<style>/synth_<style>_<NNN>.bvh (NNN counts per style from 000),
// plus out_dir/labels.csv (header file,name,style,tempo_hz,stride,frames;
// `file` relative to out_dir) and out_dir/README.txt saying the data is
// synthetic and how it was generated. Existing files of the same names are
// replaced; each is written to a temporary name and renamed. File i depends
// only on (seed, i, its style, fps, min/max_seconds), so a larger count
// extends a smaller corpus without changing it. When `files` is not null it
// receives one entry per file, in index order (also on a mid-way IOError:
// the files written so far).
Status WriteSynthCorpus(const SynthOptions& options,
                        std::vector<SynthFile>* files);

// The motion of one file as BVH text in *bvh_text: `style` at `tempo_hz`
// (> 0, <= 10) and `stride` (within the style's [min_stride, max_stride]),
// round(seconds * fps) frames (2 to 1000000), fps in [1, 1000].
// `seed` picks the start phase, heading, start position, the side of
// one-sided styles (wave, kick) and the small smooth noise on every joint.
// Returns InvalidArgument for anything out of range.
Status GenerateSynthBvh(const std::string& style, double tempo_hz,
                        double stride, double seconds, double fps,
                        uint64_t seed, std::string* bvh_text);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_SYNTH_SYNTH_H_
