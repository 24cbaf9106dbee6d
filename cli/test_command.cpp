#include "test_command.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include <unistd.h>

#include "batch/render_job.h"
#include "compare/image_compare.h"
#include "core/error.h"
#include "core/frame_pattern.h"
#include "scene/parse.h"

namespace volcast::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kExitFailed = 3;

struct CaseResult {
    fs::path folder;
    std::string name;  // the folder, as given or found
    bool passed = false;
    bool blessed = false;
    double seconds = 0.0;
    std::vector<std::string> lines;  // per frame: what it measured or why it failed
    std::string failure;             // the first reason it failed (JUnit's message)
};

// The cases under `path`: itself when it holds scene.json, else its subfolders that do, by name.
std::vector<fs::path> find_cases(const std::string& path) {
    std::error_code ec;
    if (!fs::is_directory(path, ec))
        throw InputError(path + ": not a folder (a test case is a folder with scene.json)");
    if (fs::exists(fs::path(path) / "scene.json")) return {fs::path(path)};
    std::vector<fs::path> cases;
    for (const auto& entry : fs::directory_iterator(path))
        if (entry.is_directory() && fs::exists(entry.path() / "scene.json")) cases.push_back(entry.path());
    std::sort(cases.begin(), cases.end());
    if (cases.empty()) throw InputError(path + ": no scene.json in it or in its subfolders");
    return cases;
}

struct Tolerance {
    compare::Thresholds thresholds;
    std::vector<std::string> channels;  // empty: all of the reference's
};

// tolerance.json: {"fail", "failpercent", "hardfail", "warn", "warnpercent" (numbers >= 0), "channels"
// (names)}, each optional; idiff's defaults otherwise.
Tolerance read_tolerance(const fs::path& file) {
    Tolerance t;
    if (!fs::exists(file)) return t;
    std::ifstream in(file);
    json j;
    try {
        j = json::parse(in);
    } catch (const json::exception& e) {
        throw InputError(file.string() + ": malformed JSON: " + e.what());
    }
    if (!j.is_object()) throw InputError(file.string() + ": expected a JSON object");
    const std::map<std::string, double*> numbers = {{"fail", &t.thresholds.fail},
                                                    {"failpercent", &t.thresholds.fail_percent},
                                                    {"hardfail", &t.thresholds.hard_fail},
                                                    {"warn", &t.thresholds.warn},
                                                    {"warnpercent", &t.thresholds.warn_percent}};
    for (const auto& [key, value] : j.items()) {
        if (key == "channels") {
            if (!value.is_array()) throw InputError(file.string() + ": /channels: expected an array of names");
            for (const auto& name : value) {
                if (!name.is_string() || name.get<std::string>().empty())
                    throw InputError(file.string() + ": /channels: expected channel names");
                t.channels.push_back(name.get<std::string>());
            }
        } else if (const auto it = numbers.find(key); it != numbers.end()) {
            if (!value.is_number() || !(value.get<double>() >= 0))
                throw InputError(file.string() + ": /" + key + ": expected a number >= 0");
            *it->second = value.get<double>();
        } else {
            throw InputError(file.string() + ": /" + key +
                             ": unknown key (known: fail, failpercent, hardfail, warn, warnpercent, channels)");
        }
    }
    return t;
}

std::string figures(const compare::Comparison& c, std::size_t pixels) {
    double rmse = 0;
    for (const auto& ch : c.channels) rmse = std::max(rmse, ch.rmse);
    char text[256];
    std::snprintf(text, sizeof text,
                  "max %.3g (%s at %d,%d), RMSE %.3g, %.3g%% of pixels past the threshold, SSIM %.4f", c.max_abs,
                  c.max_channel.empty() ? "-" : c.max_channel.c_str(), c.max_x, c.max_y, rmse,
                  pixels ? 100.0 * double(c.failing) / double(pixels) : 0.0, c.ssim);
    return text;
}

// Written beside the target and renamed over it: never a half-written file (a report, a blessed image).
void replace_file(const fs::path& target, const std::function<bool(const fs::path&)>& write) {
    const fs::path temporary =
        target.parent_path() / ("." + target.filename().string() + ".tmp-" + std::to_string(::getpid()));
    std::error_code ec;
    if (!write(temporary)) {
        fs::remove(temporary, ec);
        throw OutputError(target.string(), "cannot write it");
    }
    fs::rename(temporary, target, ec);
    if (ec) {
        fs::remove(temporary, ec);
        throw OutputError(target.string(), "cannot write it: " + ec.message());
    }
}

void remove_all_quietly(const fs::path& folder) {
    std::error_code ec;
    fs::remove_all(folder, ec);
}

CaseResult run_case(const fs::path& folder, const TestRequest& request) {
    CaseResult result;
    result.folder = folder;
    result.name = folder.lexically_normal().string();
    const auto start = std::chrono::steady_clock::now();
    auto fail = [&](const std::string& why) {
        if (result.failure.empty()) result.failure = why;
        result.lines.push_back(why);
    };
    const fs::path actual = folder / "actual", ref = folder / "ref", diff = folder / "diff";
    try {
        remove_all_quietly(actual);
        remove_all_quietly(diff);
        const Tolerance tolerance = read_tolerance(folder / "tolerance.json");
        // The frames go to actual/ under the scene's own file names, which ref/ holds too.
        const scene::Scene parsed = scene::load_scene(folder / "scene.json");
        batch::JobOptions options;
        options.device_selector = request.device_selector;
        options.output_override = actual / fs::path(parsed.output.pattern.text()).filename();
        batch::PreparedJob job = batch::prepare_job(folder / "scene.json", {}, options);
        const batch::JobResult rendered = batch::render_job(job, options);
        std::set<std::string> names;
        for (const fs::path& image : rendered.images) {
            const std::string name = image.filename().string();
            names.insert(name);
            if (request.update) {
                fs::create_directories(ref);
                replace_file(ref / name, [&](const fs::path& to) {
                    std::error_code ec;
                    return fs::copy_file(image, to, fs::copy_options::overwrite_existing, ec) && !ec;
                });
                result.lines.push_back(name + ": blessed");
                continue;
            }
            if (!fs::exists(ref / name)) {
                fail(name + ": no reference " + (ref / name).string() + " (bless one with --update)");
                continue;
            }
            const compare::Image a = compare::read_image(ref / name), b = compare::read_image(image);
            const compare::Comparison c = compare::compare_images(a, b, tolerance.channels, tolerance.thresholds);
            const std::string line = name + ": " + compare::to_string(c.verdict) + ", " +
                                     figures(c, std::size_t(c.width) * std::size_t(c.height));
            for (const std::string& note : c.notes) result.lines.push_back(name + ": note: " + note);
            if (c.verdict == compare::Verdict::fail) {
                fs::create_directories(diff);
                const fs::path picture = diff / (image.stem().string() + ".png");
                compare::write_difference_image(a, b, tolerance.channels, picture);
                fail(line + "; difference: " + picture.string());
            } else {
                result.lines.push_back(line);
            }
        }
        // A reference with no frame rendered for it is a frame the scene no longer makes.
        if (!request.update && fs::is_directory(ref))
            for (const auto& entry : fs::directory_iterator(ref))
                if (entry.is_regular_file() && !names.count(entry.path().filename().string()))
                    fail(entry.path().filename().string() + ": a reference the scene renders no frame for");
        if (rendered.images.empty()) fail("the scene rendered no frame");
    } catch (const std::exception& e) {
        fail(std::string("error: ") + e.what());
    }
    result.passed = result.failure.empty();
    result.blessed = request.update && result.passed;
    if (result.passed) remove_all_quietly(actual);  // a passing case leaves nothing behind
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
}

std::string xml_escaped(const std::string& text) {
    std::string out;
    for (const char c : text) {
        switch (c) {
            case '&':
                out += "&amp;";
                break;
            case '<':
                out += "&lt;";
                break;
            case '>':
                out += "&gt;";
                break;
            case '"':
                out += "&quot;";
                break;
            case '\'':
                out += "&apos;";
                break;
            default:
                // XML 1.0 has no place for other control characters.
                if (static_cast<unsigned char>(c) >= 0x20 || c == '\n' || c == '\t') out += c;
        }
    }
    return out;
}

// JUnit XML as Jenkins, GitLab and GitHub's test reporters read it: one testsuite, a testcase per case,
// <failure> with the first reason as its message and every frame's line as its text.
void write_junit(const fs::path& path, const std::vector<CaseResult>& results) {
    std::size_t failures = 0;
    double seconds = 0;
    for (const auto& r : results) failures += !r.passed, seconds += r.seconds;
    std::string xml = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
    char head[256];
    std::snprintf(head, sizeof head,
                  "<testsuites tests=\"%zu\" failures=\"%zu\" time=\"%.3f\">\n"
                  "  <testsuite name=\"volcast test\" tests=\"%zu\" failures=\"%zu\" errors=\"0\" time=\"%.3f\">\n",
                  results.size(), failures, seconds, results.size(), failures, seconds);
    xml += head;
    for (const auto& r : results) {
        char time[32];
        std::snprintf(time, sizeof time, "%.3f", r.seconds);
        xml += "    <testcase classname=\"volcast\" name=\"" + xml_escaped(r.name) + "\" time=\"" + time + "\"";
        std::string body;
        for (const auto& line : r.lines) body += line + "\n";
        if (r.passed) {
            xml += ">\n      <system-out>" + xml_escaped(body) + "</system-out>\n    </testcase>\n";
        } else {
            xml += ">\n      <failure message=\"" + xml_escaped(r.failure) + "\">" + xml_escaped(body) +
                   "</failure>\n    </testcase>\n";
        }
    }
    xml += "  </testsuite>\n</testsuites>\n";
    replace_file(path, [&](const fs::path& to) {
        std::ofstream out(to, std::ios::binary | std::ios::trunc);
        out << xml;
        out.close();
        return bool(out);
    });
}

}  // namespace

int run_test(const TestRequest& request) {
    std::vector<fs::path> cases;
    for (const std::string& path : request.paths)
        for (fs::path& c : find_cases(path)) cases.push_back(std::move(c));
    std::vector<CaseResult> results(cases.size());
    std::atomic<std::size_t> next{0};
    auto worker = [&] {
        for (std::size_t i = next++; i < cases.size(); i = next++) results[i] = run_case(cases[i], request);
    };
    const unsigned jobs = std::max(1u, std::min<unsigned>(request.jobs, unsigned(cases.size())));
    std::vector<std::thread> pool;
    for (unsigned k = 1; k < jobs; ++k) pool.emplace_back(worker);
    worker();
    for (std::thread& t : pool) t.join();

    std::size_t failed = 0;
    for (const CaseResult& r : results) {
        failed += !r.passed;
        std::printf("%s %s (%.1f s)\n", r.blessed ? "BLESSED" : r.passed ? "PASS" : "FAIL", r.name.c_str(), r.seconds);
        for (const std::string& line : r.lines) std::printf("    %s\n", line.c_str());
    }
    std::printf("%zu of %zu case(s) %s\n", results.size() - failed, results.size(),
                request.update ? "blessed" : "passed");
    if (request.junit) write_junit(*request.junit, results);
    return failed ? kExitFailed : 0;
}

}  // namespace volcast::cli
