#pragma once
// No output may be one of the job's inputs: `--stats scene.json` one typo away from replacing the scene
// by a line of JSON, a raw volume that happens to be called frame.exr. Files are compared as the file
// system knows them (device and inode), so a symlink, a hard link or "./a/../a.json" cannot slip through.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "core/frame_pattern.h"
#include "scene/scene.h"

namespace volcast::batch {

// A file the job reads or writes, and how the user named it ("the scene file", "--stats").
struct NamedFile {
    std::string role;
    std::filesystem::path path;
};

// The files a scene reads: the scene file itself, its volume file and what that reads (a detached data
// file, a NIfTI pair's .img, a DICOM series' or an image stack's slices; none for a procedural volume), and
// a transfer function's picture.
std::vector<NamedFile> scene_inputs(const scene::Scene& scene);

// Throws an InputError naming both files when an output is one of the inputs, or when two outputs are
// the same file. Only existing files can be inputs, so outputs that do not exist yet cost one stat each.
void check_outputs_spare_inputs(std::span<const NamedFile> inputs, std::span<const NamedFile> outputs);

// Throws an InputError naming the output when it would become part of the volume `volume_file` reads
// next time (a new slice in an image stack's folder, or a name its pattern matches), though no such
// file exists yet. Nothing for an empty `volume_file` (a procedural volume).
void check_outputs_join_no_source(const std::filesystem::path& volume_file, std::span<const NamedFile> outputs);

// The outputs of a job: each selected frame's file (`pattern_role` names where the pattern came from:
// "output.path" or "--output") and the statistics file, if any.
std::vector<NamedFile> job_outputs(const FramePattern& pattern, const std::string& pattern_role,
                                   std::span<const std::int64_t> frames, const std::filesystem::path* stats);

}  // namespace volcast::batch
