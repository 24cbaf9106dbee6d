#pragma once
// One scene, start to finish, in two halves: prepare_job does everything that needs no device (parse the
// scene with its overrides, check it, load and check the volume, select and name the frames, guard the
// inputs, find the frames --resume may skip), each once; render_job brings up the device and renders the
// frames, writing each image with its provenance (version, device, scene hash, settings).
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/frame_pattern.h"
#include "render/renderer.h"
#include "scene/parse.h"
#include "scene/scene.h"
#include "volume/volume.h"

namespace volcast::batch {

struct JobOptions {
    FrameSelection frames;  // --frames, --shard
    std::string device_selector;
    bool validation = false;                               // Khronos validation; any message fails the job
    std::optional<std::filesystem::path> output_override;  // --output
    std::optional<std::filesystem::path> stats;            // --stats: one JSON line per frame
    bool stats_append = false;                             // --stats-append: after what the file holds
    bool resume = false;                                   // skip frames already on disk from this scene
};

struct JobResult {
    std::vector<std::filesystem::path> images;  // one per frame rendered, in order
    std::size_t skipped = 0;                    // frames --resume found done
    std::filesystem::path image;                // the last of them
    std::string device;
    render::FrameTiming timing;
    render::ErrorEstimate error;   // the worst frame's (largest RMS)
    std::int64_t worst_frame = 0;  // which frame that was
    std::uint64_t samples = 0;     // taken by the kernels, summed over the frames
    std::string scene_hash;
};

// A job ready for the device. `volume` is empty when no frame is selected (a shard with none).
struct PreparedJob {
    scene::Scene scene;
    volume::Volume volume;
    OutputTarget output;               // where the frames go: --output, else output.path
    std::vector<std::int64_t> frames;  // selected by --frames and --shard, in order
    std::vector<std::int64_t> todo;    // those still to render (--resume skips the rest)
    std::string scene_hash;
};

// Throws the typed errors of core/error.h; touches no device and writes nothing.
PreparedJob prepare_job(const std::filesystem::path& scene_file, std::span<const scene::Override> overrides,
                        const JobOptions& options);
// The same for a scene already parsed, with its volume when the caller has loaded it already (as its file
// gave it: the scene's placement is applied here).
PreparedJob prepare_job(scene::Scene scene, const JobOptions& options, std::optional<volume::Volume> loaded = {});

// Makes SIGINT and SIGTERM stop a sequence after the frame in progress (volcast::Interrupted).
void stop_between_frames_on_signals();

// Renders the job's frames still to do, each to its file. The volume is uploaded and the pipeline built
// once for the whole sequence; then the job's voxels are released (its dims, spacing and range stay), so
// that a sequence holds the volume once, on the device, not twice.
JobResult render_job(PreparedJob& job, const JobOptions& options);

// Hash of the canonical scene and the voxels it reads: equal hashes mean the same image.
std::string scene_hash(const scene::Scene& scene, const volume::Volume& volume);

}  // namespace volcast::batch
