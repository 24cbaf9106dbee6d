#pragma once
// Messages for the user go to stderr, prefixed "volcast: ". Verbosity is process-wide and set by the CLI.
#include <string_view>

namespace volcast::log {

enum class Level { quiet = 0, normal = 1, verbose = 2 };

void set_level(Level level);
Level level();

void info(std::string_view message);    // shown unless quiet
void warn(std::string_view message);    // always shown, "warning: "
void detail(std::string_view message);  // shown only with --verbose

}  // namespace volcast::log
