// load_bench's setup: the pre-populated database and the server process.
#ifndef MOTIONDB_BENCH_LOAD_SETUP_H_
#define MOTIONDB_BENCH_LOAD_SETUP_H_

#include <sys/types.h>

#include <cstdint>
#include <string>

#include "bench/load_flags.h"
#include "core/base/status.h"

namespace motiondb {
namespace bench {
namespace load {

// Adds motions of flags.segments segments until the database holds at
// least flags.prepopulate segments: synthetic templates fitted once, then
// stored again under new names with their features jittered.
Status Prepopulate(const Flags& flags);

struct ServerProcess {
  pid_t pid = -1;
  int port = 0;
};

// Starts motiondb-server and reads its "listening on HOST:PORT" line,
// printing the progress lines ("opening...") it prints before.
bool StartServer(const Flags& flags, ServerProcess* server);
void StopServer(const ServerProcess& server);

// The motiondb-server beside this binary.
std::string DefaultServerBin(const char* argv0);

// VmRSS of a process in kB, -1 when unknown.
int64_t RssKb(pid_t pid);
// utime + stime of a process, seconds.
double CpuSeconds(pid_t pid);

}  // namespace load
}  // namespace bench
}  // namespace motiondb

#endif  // MOTIONDB_BENCH_LOAD_SETUP_H_
