// synth: writes the synthetic demo corpus (core/synth/synth.h) to a directory.
#include <climits>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "clients/cli/command_util.h"
#include "clients/cli/commands.h"
#include "clients/cli/flags.h"
#include "clients/cli/json.h"
#include "core/synth/synth.h"

namespace motiondb {
namespace cli {

int RunSynth(const Args& args) {
  FlagParser flags(
      "synth",
      "synth --out DIR [--count N] [--seed S] [--fps F] [--min-seconds S]\n"
      "           [--max-seconds S] [--styles walk,run,...] [--json]",
      "Writes a seeded synthetic BVH corpus (DIR/<style>/synth_<style>_NNN.bvh"
      "\nplus DIR/labels.csv). The motions are generated, not recorded; the "
      "same\nseed gives the same files.");
  flags.AddValue("--out", "DIR", "corpus root (created when missing)");
  flags.AddValue("--count", "N", "number of files (default 24)");
  flags.AddValue("--seed", "S", "random seed (default 1)");
  flags.AddValue("--fps", "F", "frame rate (default 60)");
  flags.AddValue("--min-seconds", "S", "shortest file (default 4)");
  flags.AddValue("--max-seconds", "S", "longest file (default 8)");
  std::string style_names;
  for (const std::string& s : SynthStyles()) {
    style_names += (style_names.empty() ? "" : ",") + s;
  }
  flags.AddValue("--styles", "NAME,...",
                 "styles, round robin (default " + style_names + ")");
  flags.AddBool("--json", "print one JSON object listing the files");
  std::string error;
  if (!flags.Parse(args, &error)) return UsageError("synth", error);
  if (flags.help()) {
    std::cout << flags.Usage();
    return kExitOk;
  }
  if (!flags.Has("--out")) return UsageError("synth", "--out DIR is required");
  SynthOptions options;
  options.out_dir = flags.Get("--out");
  long long n = 0;
  if (flags.Has("--count")) {
    if (!ParseIntFlag("--count", flags.Get("--count"), 1, 1000000, &n,
                      &error)) {
      return UsageError("synth", error);
    }
    options.count = static_cast<int>(n);
  }
  if (flags.Has("--seed")) {
    if (!ParseIntFlag("--seed", flags.Get("--seed"), 0, LLONG_MAX, &n,
                      &error)) {
      return UsageError("synth", error);
    }
    options.seed = static_cast<uint64_t>(n);
  }
  double v = 0;
  if (flags.Has("--fps")) {
    if (!ParseDoubleFlag("--fps", flags.Get("--fps"), 1, 1000, &v, &error)) {
      return UsageError("synth", error);
    }
    options.fps = v;
  }
  if (flags.Has("--min-seconds")) {
    if (!ParseDoubleFlag("--min-seconds", flags.Get("--min-seconds"), 0.001,
                         3600, &v, &error)) {
      return UsageError("synth", error);
    }
    options.min_seconds = v;
  }
  if (flags.Has("--max-seconds")) {
    if (!ParseDoubleFlag("--max-seconds", flags.Get("--max-seconds"), 0.001,
                         3600, &v, &error)) {
      return UsageError("synth", error);
    }
    options.max_seconds = v;
  }
  if (options.min_seconds > options.max_seconds) {
    if (flags.Has("--min-seconds") && !flags.Has("--max-seconds")) {
      options.max_seconds = options.min_seconds;
    } else if (flags.Has("--max-seconds") && !flags.Has("--min-seconds")) {
      options.min_seconds = options.max_seconds;
    } else {
      return UsageError("synth", "--min-seconds is larger than --max-seconds");
    }
  }
  if (flags.Has("--styles")) {
    if (!ParseNameListFlag("--styles", flags.Get("--styles"), &options.styles,
                           &error)) {
      return UsageError("synth", error);
    }
    for (const std::string& s : options.styles) {
      SynthStyleInfo info;
      Status st = GetSynthStyleInfo(s, &info);
      if (!st.ok()) return UsageError("synth", "--styles: " + st.message());
    }
  }

  std::vector<SynthFile> files;
  Status st = WriteSynthCorpus(options, &files);
  if (!st.ok()) {
    std::cerr << "motiondb synth: " << st.message() << "\n";
    return st.code() == Status::Code::kInvalidArgument ? kExitUsage
                                                       : kExitRuntime;
  }
  if (flags.Has("--json")) {
    JsonWriter w;
    w.BeginObject();
    w.KeyString("out_dir", options.out_dir);
    w.KeyInt("count", static_cast<int64_t>(files.size()));
    w.KeyInt("seed", static_cast<int64_t>(options.seed));
    w.KeyString("labels", options.out_dir + "/labels.csv");
    w.KeyBool("synthetic", true);
    w.Key("files").BeginArray();
    for (const SynthFile& f : files) {
      w.BeginObject();
      w.KeyString("path", f.path);
      w.KeyString("name", f.name);
      w.KeyString("style", f.style);
      w.KeyDouble("tempo_hz", f.tempo_hz);
      w.KeyDouble("stride", f.stride);
      w.KeyInt("frames", f.frames);
      w.EndObject();
    }
    w.EndArray();
    w.EndObject();
    std::cout << w.str() << "\n";
    return kExitOk;
  }
  for (const SynthFile& f : files) {
    char line[64];
    std::snprintf(line, sizeof(line), "  %-13s %5.3f Hz %6d frames", f.style.c_str(),
                  f.tempo_hz, f.frames);
    std::cout << f.path << line << "\n";
  }
  std::cout << "wrote " << files.size() << " synthetic BVH files and "
            << options.out_dir << "/labels.csv\n";
  return kExitOk;
}

}  // namespace cli
}  // namespace motiondb
