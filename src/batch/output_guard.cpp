#include "batch/output_guard.h"

#include <sys/stat.h>

#include <map>
#include <optional>
#include <utility>

#include "core/error.h"
#include "volume/registry.h"

namespace volcast::batch {
namespace {

// The file system's name for a file: stat follows symlinks, so every path to one file gives one id.
using FileId = std::pair<dev_t, ino_t>;

std::optional<FileId> file_id(const std::filesystem::path& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) return std::nullopt;
    return FileId{st.st_dev, st.st_ino};
}

std::string describe(const NamedFile& file) { return file.role + " " + file.path.string(); }

// "the same file", or how two different names reach it.
std::string how_same(const NamedFile& a, const NamedFile& b) {
    std::error_code ec;
    const auto normal = [&](const std::filesystem::path& p) {
        return std::filesystem::absolute(p, ec).lexically_normal();
    };
    if (normal(a.path) == normal(b.path)) return "the same file";
    const auto real_a = std::filesystem::weakly_canonical(a.path, ec);
    const auto real_b = std::filesystem::weakly_canonical(b.path, ec);
    if (!ec && real_a == real_b) return "the same file, through a symbolic link";
    return "the same file, through a hard link";
}

}  // namespace

std::vector<NamedFile> scene_inputs(const scene::Scene& scene) {
    std::vector<NamedFile> inputs;
    if (!scene.source.empty()) inputs.push_back({"the scene file", scene.source});
    if (!scene.volume.file.empty()) {
        for (const std::filesystem::path& file : volume::source_files(scene.volume.file))
            inputs.push_back({file == scene.volume.file ? "the volume file" : "a file the volume reads", file});
    }
    if (scene.transfer_function.image)
        inputs.push_back({"the transfer function's image", scene.transfer_function.image->file});
    return inputs;
}

std::vector<NamedFile> job_outputs(const FramePattern& pattern, const std::string& pattern_role,
                                   std::span<const std::int64_t> frames, const std::filesystem::path* stats) {
    std::vector<NamedFile> outputs;
    outputs.reserve(frames.size() + 1);
    for (const std::int64_t f : frames) {
        const std::string role = pattern.has_field()
                                     ? "frame " + std::to_string(f) + " of " + pattern_role + " " + pattern.text() + ":"
                                     : pattern_role;
        outputs.push_back({role, pattern.name(f)});
    }
    if (stats) outputs.push_back({"--stats", *stats});
    return outputs;
}

void check_outputs_spare_inputs(std::span<const NamedFile> inputs, std::span<const NamedFile> outputs) {
    std::map<FileId, const NamedFile*> input_ids;
    for (const auto& input : inputs)
        if (const auto id = file_id(input.path)) input_ids.emplace(*id, &input);
    // Outputs against each other too (--stats naming a frame): by id where the file exists, else by its
    // normalized absolute path, since neither exists yet.
    std::map<FileId, const NamedFile*> output_ids;
    std::map<std::filesystem::path, const NamedFile*> output_paths;
    for (const auto& output : outputs) {
        if (const auto id = file_id(output.path)) {
            if (const auto it = input_ids.find(*id); it != input_ids.end())
                throw InputError(describe(output) + " would overwrite " + describe(*it->second) + " (" +
                                 how_same(output, *it->second) + "); write the output elsewhere");
            if (const auto [it, fresh] = output_ids.emplace(*id, &output); !fresh)
                throw InputError(describe(output) + " and " + describe(*it->second) + " are " +
                                 how_same(output, *it->second) + "; give them different names");
        }
        std::error_code ec;
        const auto normal = std::filesystem::absolute(output.path, ec).lexically_normal();
        if (const auto [it, fresh] = output_paths.emplace(normal, &output); !fresh)
            throw InputError(describe(output) + " and " + describe(*it->second) +
                             " are the same file; give them different names");
    }
}

void check_outputs_join_no_source(const std::filesystem::path& volume_file, std::span<const NamedFile> outputs) {
    if (volume_file.empty()) return;
    for (const auto& output : outputs)
        if (volume::source_would_read(volume_file, output.path))
            throw InputError(describe(output) + " would become a slice of the volume " + volume_file.string() +
                             " (an image stack) the next time it is read; write the output elsewhere");
}

}  // namespace volcast::batch
