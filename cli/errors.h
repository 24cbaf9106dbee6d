#pragma once
// The one table from an error's type to its exit code, and the one place that phrases command-line hints
// for the facts the lower rooms report (which device, which frames).
#include <cstdio>
#include <exception>
#include <new>
#include <string>

#include "core/error.h"

namespace volcast::cli {

inline constexpr int kExitSuccess = 0;
inline constexpr int kExitRuntime = 1;  // the machine could not: no device, out of memory, a failed write
inline constexpr int kExitInput = 2;    // the input is wrong: a scene, a volume, an option, a clashing output

// What the user reads (after "volcast: error: ") and the exit code, for any exception. Checked in order:
// the most specific type first.
struct Verdict {
    std::string message;
    int exit_code;
};

inline Verdict judge(const std::exception& error) {
    if (const auto* e = dynamic_cast<const Interrupted*>(&error))
        return {"stopped by signal " + std::to_string(e->signal) +
                    " after the frame in progress; the frames written are complete",
                128 + e->signal};  // 130 for SIGINT, 143 for SIGTERM, as shells report them
    if (const auto* e = dynamic_cast<const UsageError*>(&error)) {
        const char* option = e->subject == UsageError::Subject::frame_range ? "--frames" : "--shard";
        return {std::string(option) + " " + e->what(), kExitInput};
    }
    if (dynamic_cast<const InputError*>(&error)) return {error.what(), kExitInput};
    if (const auto* e = dynamic_cast<const DeviceError*>(&error)) {
        using Kind = DeviceError::Kind;
        const char* hint = e->kind == Kind::none_fits       ? "\n  (run `volcast devices` to see them)"
                           : e->kind == Kind::out_of_memory ? "; try a smaller output or another --device"
                           : e->kind == Kind::over_limit    ? "; try another --device"
                                                            : "";
        return {e->what() + std::string(hint), kExitRuntime};
    }
    if (dynamic_cast<const RuntimeError*>(&error)) return {error.what(), kExitRuntime};
    if (dynamic_cast<const std::bad_alloc*>(&error))
        return {"out of memory; try a smaller volume or output size", kExitRuntime};
    return {std::string("internal: ") + error.what(), kExitRuntime};
}

}  // namespace volcast::cli
