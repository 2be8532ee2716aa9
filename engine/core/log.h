#pragma once
// Small levelled logger. Library code logs here (stderr by default) and never writes to stdout.
#include <functional>
#include <sstream>
#include <string>
#include <string_view>

namespace rescan::log {

enum class Level { kError = 0, kWarn = 1, kInfo = 2, kDebug = 3 };

// Messages above this level are dropped. Default kWarn; the CLI raises it with -v.
void setLevel(Level level);
Level level();

// Replace the sink (default: one line to stderr, prefixed "rescan: <level>: "). Tests capture with it.
using Sink = std::function<void(Level, std::string_view)>;
void setSink(Sink sink);
void resetSink();

void write(Level level, std::string_view message);

template <typename... Args>
void logf(Level lv, const Args&... args) {
  if (static_cast<int>(lv) > static_cast<int>(level())) return;
  std::ostringstream os;
  (os << ... << args);
  write(lv, os.str());
}
template <typename... Args> void error(const Args&... a) { logf(Level::kError, a...); }
template <typename... Args> void warn(const Args&... a) { logf(Level::kWarn, a...); }
template <typename... Args> void info(const Args&... a) { logf(Level::kInfo, a...); }
template <typename... Args> void debug(const Args&... a) { logf(Level::kDebug, a...); }

}  // namespace rescan::log
