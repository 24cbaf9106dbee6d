#include "compare_command.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <utility>

#include "core/error.h"
#include "core/frame_pattern.h"
#include "core/image_format.h"

namespace volcast::cli {
namespace {

namespace fs = std::filesystem;

constexpr int kExitFailed = 3;

struct Pair {
    std::string label;  // the frame, or the file name, for messages
    fs::path a, b;
};

bool is_image(const fs::path& path) {
    const std::string ext = path.extension().string();
    return ext == ".exr" || ext == ".png" || ext == ".tif" || ext == ".tiff" || ext == ".jpg" || ext == ".hdr";
}

// The frames of a pattern found on disk: number -> file.
std::map<std::int64_t, fs::path> frames_on_disk(const FramePattern& pattern) {
    std::map<std::int64_t, fs::path> frames;
    const fs::path folder = fs::path(pattern.name(0)).parent_path();
    std::error_code ec;
    for (fs::directory_iterator it(folder.empty() ? fs::path(".") : folder, ec), end; !ec && it != end;
         it.increment(ec)) {
        const fs::path candidate = folder.empty() ? it->path().filename() : it->path();
        if (const auto frame = pattern.frame_of(candidate.string())) frames[*frame] = candidate;
    }
    return frames;
}

std::vector<Pair> pairs_of(const std::string& a, const std::string& b) {
    std::error_code ec;
    const bool folders = fs::is_directory(a, ec) && fs::is_directory(b, ec);
    if (folders) {
        std::map<std::string, std::pair<fs::path, fs::path>> by_name;
        for (const auto& [folder, first] : {std::pair{a, true}, std::pair{b, false}})
            for (const auto& entry : fs::directory_iterator(folder))
                if (entry.is_regular_file() && is_image(entry.path()))
                    (first ? by_name[entry.path().filename().string()].first
                           : by_name[entry.path().filename().string()].second) = entry.path();
        std::vector<Pair> pairs;
        for (const auto& [name, files] : by_name) {
            if (files.first.empty() || files.second.empty())
                throw InputError(name + ": in " + (files.first.empty() ? b : a) + " but not in " +
                                 (files.first.empty() ? a : b));
            pairs.push_back({name, files.first, files.second});
        }
        if (pairs.empty()) throw InputError(a + " and " + b + ": no images to compare");
        return pairs;
    }
    const FramePattern pa = FramePattern::parse(a), pb = FramePattern::parse(b);
    if (pa.has_field() != pb.has_field())
        throw InputError("compare two images, two folders or two frame patterns; got " + a + " and " + b);
    if (!pa.has_field()) return {{fs::path(a).filename().string(), a, b}};
    const auto fa = frames_on_disk(pa), fb = frames_on_disk(pb);
    std::vector<Pair> pairs;
    for (const auto& [frame, file] : fa) {
        if (!fb.count(frame))
            throw InputError("frame " + std::to_string(frame) + ": " + file.string() + " has no counterpart " +
                             pb.name(frame));
        pairs.push_back({"frame " + std::to_string(frame), file, fb.at(frame)});
    }
    for (const auto& [frame, file] : fb)
        if (!fa.count(frame))
            throw InputError("frame " + std::to_string(frame) + ": " + file.string() + " has no counterpart " +
                             pa.name(frame));
    if (pairs.empty()) throw InputError(a + ": no frames found");
    return pairs;
}

std::string number(double v) {
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", v);
    return text;
}

nlohmann::json json_of(const Pair& pair, const compare::Comparison& c) {
    nlohmann::json channels = nlohmann::json::object();
    for (const auto& s : c.channels)
        channels[s.name] = {{"rmse", s.rmse},
                            {"psnr", std::isinf(s.psnr) ? nlohmann::json("inf") : nlohmann::json(s.psnr)},
                            {"max", std::isinf(s.max_abs) ? nlohmann::json("inf") : nlohmann::json(s.max_abs)},
                            {"max_at", {s.max_x, s.max_y}},
                            {"nonfinite_mismatches", s.nonfinite_mismatches}};
    const double n = double(c.width) * double(c.height);
    return {{"a", pair.a.string()},
            {"b", pair.b.string()},
            {"width", c.width},
            {"height", c.height},
            {"channels", channels},
            {"ssim", c.ssim},
            {"ssim_of", c.ssim_of},
            {"failing_pixels", c.failing},
            {"failing_percent", n > 0 ? 100.0 * double(c.failing) / n : 0.0},
            {"warning_pixels", c.warning},
            {"verdict", compare::to_string(c.verdict)},
            {"notes", c.notes}};
}

void print_text(const Pair& pair, const compare::Comparison& c, const compare::Thresholds& t) {
    std::printf("%s vs %s: %dx%d\n", pair.a.c_str(), pair.b.c_str(), c.width, c.height);
    for (const auto& s : c.channels)
        std::printf("  %-6s RMSE %s, PSNR %s dB, max %s at (%d, %d)%s\n", s.name.c_str(), number(s.rmse).c_str(),
                    number(s.psnr).c_str(), number(s.max_abs).c_str(), s.max_x, s.max_y,
                    s.nonfinite_mismatches
                        ? (", " + std::to_string(s.nonfinite_mismatches) + " NaN/Inf mismatches").c_str()
                        : "");
    const double n = double(c.width) * double(c.height);
    std::printf("  SSIM %.6f (%s); %zu pixel(s) (%.3g%%) over --fail %s, worst %s at (%d, %d) in %s\n", c.ssim,
                c.ssim_of.c_str(), c.failing, n > 0 ? 100.0 * double(c.failing) / n : 0.0, number(t.fail).c_str(),
                number(c.max_abs).c_str(), c.max_x, c.max_y, c.max_channel.empty() ? "-" : c.max_channel.c_str());
    for (const auto& note : c.notes) std::printf("  note: %s\n", note.c_str());
    std::printf("  %s\n", compare::to_string(c.verdict));
}

}  // namespace

int run_compare(const CompareRequest& request) {
    const std::vector<Pair> pairs = pairs_of(request.a, request.b);
    const bool sequence = pairs.size() > 1 || fs::is_directory(request.a);
    if (request.diff && sequence) fs::create_directories(*request.diff);
    nlohmann::json frames = nlohmann::json::array();
    bool failed = false;
    // The worst frame: the most NaN/Inf mismatches, then the largest RMSE of any channel.
    std::pair<std::size_t, double> worst_score{0, -1.0};
    std::string worst;
    for (const Pair& pair : pairs) {
        const compare::Image a = compare::read_image(pair.a), b = compare::read_image(pair.b);
        const compare::Comparison c = compare::compare_images(a, b, request.channels, request.thresholds);
        failed = failed || c.verdict == compare::Verdict::fail;
        std::pair<std::size_t, double> score{0, 0.0};
        for (const auto& s : c.channels) {
            score.first += s.nonfinite_mismatches;
            score.second = std::max(score.second, s.rmse);
        }
        if (score > worst_score) {
            worst_score = score;
            worst = pair.label;
        }
        if (request.json)
            frames.push_back(json_of(pair, c));
        else
            print_text(pair, c, request.thresholds);
        if (request.diff) {
            const fs::path out = sequence
                                     ? fs::path(*request.diff) / fs::path(pair.a).filename().replace_extension(".png")
                                     : fs::path(*request.diff);
            const double scale = compare::write_difference_image(a, b, request.channels, out);
            if (request.json)
                frames.back()["diff"] = {{"file", out.string()}, {"scale", scale}};
            else
                std::printf("  difference image %s: black 0 .. white %s\n", out.c_str(), number(scale).c_str());
        }
    }
    if (request.json) {
        nlohmann::json out = sequence ? nlohmann::json{{"frames", frames}, {"worst", worst}} : frames.front();
        out["verdict"] = failed ? "FAILURE" : "PASS";
        std::printf("%s\n", out.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
    } else if (sequence) {
        std::printf("%zu frame(s) compared; the worst is %s; %s\n", pairs.size(), worst.c_str(),
                    failed ? "FAILURE" : "PASS");
    }
    return failed ? kExitFailed : 0;
}

}  // namespace volcast::cli
