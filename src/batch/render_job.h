#pragma once
// One scene, start to finish: load its volume, bring up the device, render, write the image with its
// provenance (version, device, scene hash, settings). Frame sequences will grow here.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/frame_pattern.h"
#include "render/renderer.h"
#include "scene/scene.h"
#include "volume/volume.h"

namespace volcast::batch {

struct JobOptions {
    FrameSelection frames;                                // --frames, --shard
    std::string device_selector;
    bool validation = false;                              // Khronos validation; any message fails the job
    std::optional<std::filesystem::path> output_override; // --output
    std::optional<std::filesystem::path> stats;           // --stats: one JSON line per frame
    bool resume = false;                                  // skip frames already on disk from this scene
};

struct JobResult {
    std::vector<std::filesystem::path> images;           // one per frame rendered, in order
    std::size_t skipped = 0;                              // frames --resume found done
    std::filesystem::path image;                          // the last of them
    std::string device;
    render::FrameTiming timing;
    render::ErrorEstimate error;                          // the worst frame's (largest RMS)
    std::int64_t worst_frame = 0;                         // which frame that was
    std::uint64_t samples = 0;                            // taken by the kernels, summed over the frames
    std::string scene_hash;
};

// Thrown between frames when SIGINT or SIGTERM arrived: every frame written so far is complete.
struct Interrupted {
    int signal = 0;
};

// Makes SIGINT and SIGTERM stop a sequence after the frame in progress (see Interrupted).
void stop_between_frames_on_signals();

// Renders the frames the options select (all of them by default), each to its file. The volume is
// uploaded and the pipeline built once for the whole sequence.
JobResult render_scene(const scene::Scene& scene, const JobOptions& options);

// Hash of the canonical scene and the voxels it reads: equal hashes mean the same image.
std::string scene_hash(const scene::Scene& scene, const volume::Volume& volume);

}  // namespace volcast::batch
