// synth: writes the synthetic demo corpus (core/synth/synth.h) to a directory.
#include <climits>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "clients/cli/command_util.h"
#include "clients/cli/commands.h"
#include "clients/cli/json_output.h"
#include "core/synth/synth.h"

namespace motiondb {
namespace cli {

namespace {

struct SynthFlags {
  SynthOptions options;
  long long seed = 0;
  std::string styles;
  bool json = false;
  CLI::Option* out_option = nullptr;
  CLI::Option* seed_option = nullptr;
  CLI::Option* min_seconds_option = nullptr;
  CLI::Option* max_seconds_option = nullptr;
  CLI::Option* styles_option = nullptr;
};

void AddSynthFlags(CLI::App* app, SynthFlags* f) {
  SetUpCommand(
      app, "synth",
      "synth --out DIR [--count N] [--seed S] [--fps F] [--min-seconds S]\n"
      "           [--max-seconds S] [--styles walk,run,...] [--json]",
      "Writes a seeded synthetic BVH corpus (DIR/<style>/synth_<style>_NNN.bvh"
      "\nplus DIR/labels.csv). The motions are generated, not recorded; the "
      "same\nseed gives the same files.");
  SynthOptions& o = f->options;
  f->out_option = app->add_option("--out", o.out_dir,
                                  "corpus root (created when missing)")
                      ->type_name("DIR");
  app->add_option("--count", o.count, "number of files (default 24)")
      ->type_name("N")
      ->transform(IntRange(1, 1000000));
  f->seed_option = app->add_option("--seed", f->seed, "random seed (default 1)")
                       ->type_name("S")
                       ->transform(IntRange(0, LLONG_MAX));
  app->add_option("--fps", o.fps, "frame rate (default 60)")
      ->type_name("F")
      ->transform(NumberRange(1, 1000));
  f->min_seconds_option =
      app->add_option("--min-seconds", o.min_seconds,
                      "shortest file (default 4)")
          ->type_name("S")
          ->transform(NumberRange(0.001, 3600));
  f->max_seconds_option =
      app->add_option("--max-seconds", o.max_seconds,
                      "longest file (default 8)")
          ->type_name("S")
          ->transform(NumberRange(0.001, 3600));
  std::string style_names;
  for (const std::string& s : SynthStyles()) {
    style_names += (style_names.empty() ? "" : ",") + s;
  }
  f->styles_option =
      app->add_option("--styles", f->styles,
                      "styles, round robin (default " + style_names + ")")
          ->type_name("NAME,...");
  app->add_flag("--json", f->json, "print one JSON object listing the files")
      ->disable_flag_override();
}

// Checks what CLI11 cannot: the length range and the style names.
bool FinishSynthOptions(SynthFlags* f, std::string* error) {
  SynthOptions& o = f->options;
  if (f->seed_option->count() > 0) o.seed = static_cast<uint64_t>(f->seed);
  const bool min_given = f->min_seconds_option->count() > 0;
  const bool max_given = f->max_seconds_option->count() > 0;
  if (o.min_seconds > o.max_seconds) {
    if (min_given && !max_given) {
      o.max_seconds = o.min_seconds;
    } else if (max_given && !min_given) {
      o.min_seconds = o.max_seconds;
    } else {
      *error = "--min-seconds is larger than --max-seconds";
      return false;
    }
  }
  if (f->styles_option->count() > 0) {
    if (!ParseNameList("--styles", f->styles, &o.styles, error)) return false;
    for (const std::string& s : o.styles) {
      SynthStyleInfo info;
      Status st = GetSynthStyleInfo(s, &info);
      if (!st.ok()) {
        *error = "--styles: " + st.message();
        return false;
      }
    }
  }
  return true;
}

void PrintSynthJson(const SynthOptions& options,
                    const std::vector<SynthFile>& files) {
  Json list = Json::array();
  for (const SynthFile& f : files) {
    Json file;
    file["path"] = f.path;
    file["name"] = f.name;
    file["style"] = f.style;
    file["tempo_hz"] = f.tempo_hz;
    file["stride"] = f.stride;
    file["frames"] = f.frames;
    list.push_back(std::move(file));
  }
  Json out;
  out["out_dir"] = options.out_dir;
  out["count"] = static_cast<int64_t>(files.size());
  out["seed"] = static_cast<int64_t>(options.seed);
  out["labels"] = options.out_dir + "/labels.csv";
  out["synthetic"] = true;
  out["files"] = std::move(list);
  PrintJson(out);
}

void PrintSynthText(const SynthOptions& options,
                    const std::vector<SynthFile>& files) {
  for (const SynthFile& f : files) {
    char line[64];
    std::snprintf(line, sizeof(line), "  %-13s %5.3f Hz %6d frames",
                  f.style.c_str(), f.tempo_hz, f.frames);
    std::cout << f.path << line << "\n";
  }
  std::cout << "wrote " << files.size() << " synthetic BVH files and "
            << options.out_dir << "/labels.csv\n";
}

}  // namespace

int RunSynth(const Args& args) {
  CLI::App app;
  SynthFlags flags;
  AddSynthFlags(&app, &flags);
  const int rc = ParseCommand(&app, args);
  if (rc >= 0) return rc;
  if (flags.out_option->count() == 0) {
    return UsageError("synth", "--out DIR is required");
  }
  std::string error;
  if (!FinishSynthOptions(&flags, &error)) return UsageError("synth", error);
  std::vector<SynthFile> files;
  Status st = WriteSynthCorpus(flags.options, &files);
  if (!st.ok()) {
    std::cerr << "motiondb synth: " << st.message() << "\n";
    return st.code() == Status::Code::kInvalidArgument ? kExitUsage
                                                       : kExitRuntime;
  }
  if (flags.json) {
    PrintSynthJson(flags.options, files);
  } else {
    PrintSynthText(flags.options, files);
  }
  return kExitOk;
}

}  // namespace cli
}  // namespace motiondb
