#pragma once
// Errors carry their full, user-facing context (file, JSON pointer, byte offset) in the message.
// Library code throws; only cli/ maps the kind of error to an exit code.
#include <stdexcept>
#include <string>

namespace volcast {

// The user's input is wrong: a scene, a volume file, a command-line value. Exit code 2.
class InputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// The machine cannot do what was asked: no Vulkan device, out of memory, a failed write. Exit code 1.
class RuntimeError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

}  // namespace volcast
