#pragma once
// What can go wrong, as types. Each carries its context as fields (the file, the JSON pointer, the byte
// offset, the device's state) and a message for the user in what(). Library code throws and states facts;
// only cli/ maps a type to an exit code and phrases command-line hints (cli/exit_codes.h).
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace volcast {

class Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// The user's input is wrong: a scene, a volume file, a command-line value, an output that would
// overwrite an input. Exit code 2.
class InputError : public Error {
public:
    using Error::Error;
};

// A value of the scene: `where` is "FILE:LINE:COL" (or the --set override that placed it), `pointer` the
// JSON pointer. what() reads "WHERE: POINTER: REASON".
class SceneError : public InputError {
public:
    SceneError(std::string where, std::string pointer, std::string reason)
        : InputError(where + ": " + (pointer.empty() ? "/" : pointer) + ": " + reason), where(std::move(where)),
          pointer(std::move(pointer)), reason(std::move(reason)) {}
    std::string where, pointer, reason;
};

// A volume file whose bytes are wrong; `byte_offset` where a field or the data is at fault.
class VolumeError : public InputError {
public:
    VolumeError(std::string file, std::optional<std::uint64_t> byte_offset, std::string reason)
        : InputError(file + ": " + (byte_offset ? "byte " + std::to_string(*byte_offset) + ": " : "") + reason),
          file(std::move(file)), byte_offset(byte_offset), reason(std::move(reason)) {}
    std::string file;
    std::optional<std::uint64_t> byte_offset;
    std::string reason;
};

// A command-line value the lower rooms parse or judge (a frame range, a shard). `subject` says which, so
// the CLI can name its own option: the rooms below it know no flags.
class UsageError : public InputError {
public:
    enum class Subject : std::uint8_t { frame_range, shard };
    UsageError(Subject subject, std::string value, std::string reason)
        : InputError(value + ": " + reason), subject(subject), value(std::move(value)), reason(std::move(reason)) {}
    Subject subject;
    std::string value, reason;
};

// The machine cannot do what was asked: a failed write, a Vulkan failure. Exit code 1.
class RuntimeError : public Error {
public:
    using Error::Error;
};

// The Vulkan device: there is none, none fits the selector, it ran out of memory, or the volume exceeds
// its limits. The CLI turns the kind into a hint about its own options.
class DeviceError : public RuntimeError {
public:
    enum class Kind : std::uint8_t { no_driver, none_fits, out_of_memory, over_limit };
    DeviceError(Kind kind, const std::string& what) : RuntimeError(what), kind(kind) {}
    Kind kind;
};

// An image or statistics file that could not be written.
class OutputError : public RuntimeError {
public:
    OutputError(std::string file, const std::string& reason)
        : RuntimeError(file + ": " + reason), file(std::move(file)) {}
    std::string file;
};

// SIGINT or SIGTERM stopped a sequence between frames: every frame written so far is complete.
class Interrupted : public Error {
public:
    explicit Interrupted(int signal) : Error("stopped by signal " + std::to_string(signal)), signal(signal) {}
    int signal;
};

}  // namespace volcast
