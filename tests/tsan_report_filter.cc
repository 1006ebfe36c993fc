// ThreadSanitizer's report hook for the TSan test binaries (linked only with
// -DMOTIONDB_TSAN=ON, compiled without instrumentation: it runs inside the
// runtime's report path).
//
// tsan.supp's race_top lines judge a report by the top frame of each access.
// When grpc++ or protobuf header code calls an inline C++ standard library
// helper (std::string, std::function, std::atomic, operator delete), that
// helper is the top frame, and the library code the rule means sits just
// beneath it; likewise for protoc's generated message code that grpc++
// calls (a message gRPC owns, destroyed by grpc++). This hook applies the
// same rule to the first frame outside the standard library, the sanitizer
// runtime and generated code: a race with an access stack whose first such
// frame is in a race_top header prefix, or in a called_from_lib module, of
// the file TSAN_OPTIONS names is suppressed. Only the racing accesses'
// stacks are judged, never thread-creation or allocation stacks, so a race
// whose first own frame is our code (tests/tsan_race_canary.cc) is reported.
#include <sanitizer/common_interface_defs.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>

extern "C" {
int __tsan_get_report_data(void* report, const char** description, int* count, int* stack_count,
                           int* mop_count, int* loc_count, int* mutex_count, int* thread_count,
                           int* unique_tid_count, void** sleep_trace, unsigned long trace_size);
int __tsan_get_report_mop(void* report, unsigned long idx, int* tid, void** addr, int* size,
                          int* write, int* atomic, void** trace, unsigned long trace_size);
}

namespace __tsan {
struct ReportDesc;
// The runtime's weak hook: called before a report is printed; true drops it.
bool OnReport(const ReportDesc* report, bool suppressed);
}  // namespace __tsan

namespace {

constexpr int kMaxPatterns = 128;
constexpr int kPatternSize = 128;

struct Patterns {
  char header[kMaxPatterns][kPatternSize];  // race_top: file prefixes
  char module[kMaxPatterns][kPatternSize];  // called_from_lib: module names
  int headers = 0;
  int modules = 0;
};

void CopyPattern(const char* from, char* to) {
  const size_t n = std::min(std::strlen(from), static_cast<size_t>(kPatternSize - 1));
  std::memcpy(to, from, n);
  to[n] = '\0';
}

// The suppressions file named by TSAN_OPTIONS (suppressions=PATH).
void LoadPatterns(Patterns* p) {
  const char* options = std::getenv("TSAN_OPTIONS");
  const char* at = options ? std::strstr(options, "suppressions=") : nullptr;
  if (at == nullptr) return;
  char path[1024];
  std::snprintf(path, sizeof(path), "%s", at + std::strlen("suppressions="));
  path[std::strcspn(path, ": ")] = '\0';
  FILE* file = std::fopen(path, "r");
  if (file == nullptr) return;
  char line[512];
  while (std::fgets(line, sizeof(line), file) != nullptr) {
    line[std::strcspn(line, "\r\n")] = '\0';
    const char* race_top = "race_top:";
    const char* from_lib = "called_from_lib:";
    if (std::strncmp(line, race_top, std::strlen(race_top)) == 0 && p->headers < kMaxPatterns)
      CopyPattern(line + std::strlen(race_top), p->header[p->headers++]);
    else if (std::strncmp(line, from_lib, std::strlen(from_lib)) == 0 && p->modules < kMaxPatterns)
      CopyPattern(line + std::strlen(from_lib), p->module[p->modules++]);
  }
  std::fclose(file);
}

bool EndsWith(const char* text, const char* suffix) {
  const size_t n = std::strlen(text), m = std::strlen(suffix);
  return n >= m && std::strcmp(text + n - m, suffix) == 0;
}

// Frames judged by their caller: the C++ standard library, the sanitizer
// runtime, and protoc's generated message code (*.pb.cc, *.pb.h), which
// both our handlers and grpc++ call.
bool IsTransparent(const char* file, const char* module) {
  return std::strncmp(file, "/usr/include/c++/", 17) == 0 ||
         std::strstr(file, "libsanitizer/") != nullptr ||
         std::strstr(module, "libtsan.so") != nullptr ||
         std::strstr(module, "libstdc++.so") != nullptr || EndsWith(file, ".pb.cc") ||
         EndsWith(file, ".pb.h");
}

bool IsLibraryCode(const Patterns& p, const char* file, const char* module) {
  for (int i = 0; i < p.headers; ++i)
    if (std::strncmp(file, p.header[i], std::strlen(p.header[i])) == 0) return true;
  for (int i = 0; i < p.modules; ++i)
    if (std::strstr(module, p.module[i]) != nullptr) return true;
  return false;
}

// Whether the first frame of `trace` that is not transparent, inlined
// frames included, is library code.
bool StartsInLibraryCode(const Patterns& p, void* const* trace, int frames) {
  char out[4096];
  for (int i = 0; i < frames; ++i) {
    if (i > 0 && trace[i] == trace[i - 1]) continue;  // inlined frames share a pc
    __sanitizer_symbolize_pc(trace[i], "%s|%m", out, sizeof(out));
    for (const char* frame = out; *frame != '\0'; frame += std::strlen(frame) + 1) {
      const char* bar = std::strchr(frame, '|');
      if (bar == nullptr) continue;
      char file[1024];
      std::snprintf(file, sizeof(file), "%.*s", static_cast<int>(bar - frame), frame);
      if (IsTransparent(file, bar + 1)) continue;
      return IsLibraryCode(p, file, bar + 1);
    }
  }
  return false;
}

// Read before main, while there is one thread.
const Patterns patterns = [] {
  Patterns p;
  LoadPatterns(&p);
  return p;
}();

}  // namespace

namespace __tsan {

bool OnReport(const ReportDesc* report, bool suppressed) {
  if (suppressed) return true;
  void* rep = const_cast<ReportDesc*>(report);
  const char* description = nullptr;
  int count = 0, stacks = 0, mops = 0, locs = 0, mutexes = 0, threads = 0, tids = 0;
  void* sleep_trace[1];
  if (!__tsan_get_report_data(rep, &description, &count, &stacks, &mops, &locs, &mutexes, &threads,
                              &tids, sleep_trace, 1) ||
      std::strcmp(description, "data-race") != 0) {
    return false;
  }
  for (int m = 0; m < mops; ++m) {
    int tid = 0, size = 0, write = 0, atomic = 0;
    void* addr = nullptr;
    void* trace[64] = {};
    if (!__tsan_get_report_mop(rep, m, &tid, &addr, &size, &write, &atomic, trace, 64)) continue;
    int frames = 0;
    while (frames < 64 && trace[frames] != nullptr) ++frames;
    if (StartsInLibraryCode(patterns, trace, frames)) return true;
  }
  return false;
}

}  // namespace __tsan
