#include "server/open_progress.h"

#include <cstdio>

namespace motiondb {

std::string DescribeOpenProgress(const OpenProgress& p) {
  const std::string counts =
      std::to_string(p.done) + " of " + std::to_string(p.total) + " motions";
  switch (p.stage) {
    case OpenProgress::Stage::kRecomputing: return "recomputing the features of " + counts;
    case OpenProgress::Stage::kIndexing: return "indexing " + counts;
  }
  return counts;
}

OpenReporter::OpenReporter(MotionDbService* service, std::ostream* out,
                           std::chrono::steady_clock::duration interval)
    : service_(service),
      out_(out),
      interval_(interval),
      start_(std::chrono::steady_clock::now()),
      last_line_(start_) {}

Status OpenReporter::Report(const OpenProgress& p) {
  const std::string what = DescribeOpenProgress(p);
  if (service_ != nullptr) service_->SetOpening("opening the store: " + what);
  const auto now = std::chrono::steady_clock::now();
  if (p.done != 0 && p.done != p.total && now - last_line_ < interval_) return Status::OK();
  last_line_ = now;
  char seconds[32];
  std::snprintf(seconds, sizeof(seconds), "%.1f s",
                std::chrono::duration<double>(now - start_).count());
  *out_ << "opening: " << what << ", " << seconds << std::endl;
  return Status::OK();
}

}  // namespace motiondb
