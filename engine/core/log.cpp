#include "engine/core/log.h"

#include <atomic>
#include <cstdio>
#include <mutex>
#include <string>

#include "engine/core/text.h"

namespace rescan::log {
namespace {
std::atomic<int> g_level{static_cast<int>(Level::kWarn)};
std::mutex g_mutex;
Sink g_sink;

const char* name(Level lv) {
  switch (lv) {
    case Level::kError: return "error";
    case Level::kWarn: return "warning";
    case Level::kInfo: return "info";
    case Level::kDebug: return "debug";
  }
  return "?";
}
}  // namespace

void setLevel(Level lv) { g_level.store(static_cast<int>(lv)); }
Level level() { return static_cast<Level>(g_level.load()); }

void setSink(Sink sink) {
  std::lock_guard lock(g_mutex);
  g_sink = std::move(sink);
}
void resetSink() { setSink(nullptr); }

void write(Level lv, std::string_view message) {
  if (static_cast<int>(lv) > g_level.load()) return;
  std::lock_guard lock(g_mutex);
  if (g_sink) {
    g_sink(lv, message);
    return;
  }
  const std::string line = text::printable(message);  // one line, whatever bytes the message echoes
  std::fprintf(stderr, "rescan: %s: %s\n", name(lv), line.c_str());
}

}  // namespace rescan::log
