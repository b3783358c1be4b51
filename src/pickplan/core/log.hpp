#pragma once
// One small logger for the whole project (spdlog underneath, kept out of this header).
// Quiet by default: only warnings and errors, on stderr.
#include <string_view>

namespace pickplan::log {

enum class Level { kDebug, kInfo, kWarn, kError, kOff };

void set_level(Level level);
Level level();
void debug(std::string_view msg);
void info(std::string_view msg);
void warn(std::string_view msg);
void error(std::string_view msg);

}  // namespace pickplan::log
