#include "core/log.h"

#include <atomic>
#include <cstdio>
#include <mutex>

namespace volcast::log {
namespace {
std::atomic<Level> g_level{Level::normal};
std::mutex g_mutex;

void emit(std::string_view prefix, std::string_view message) {
    std::lock_guard lock(g_mutex);
    std::fprintf(stderr, "volcast: %.*s%.*s\n", int(prefix.size()), prefix.data(), int(message.size()), message.data());
}
}  // namespace

void set_level(Level level) { g_level = level; }
Level level() { return g_level; }

void info(std::string_view message) {
    if (g_level >= Level::normal) emit("", message);
}
void warn(std::string_view message) { emit("warning: ", message); }
void detail(std::string_view message) {
    if (g_level >= Level::verbose) emit("", message);
}

}  // namespace volcast::log
