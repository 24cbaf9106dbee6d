#include "batch/quick_scene.h"

#include <algorithm>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "scene/presets.h"

namespace volcast::batch {

namespace {

// Pretty JSON that keeps each innermost array (a point, a vector) on one line, as a person writes a scene.
void write_json(const nlohmann::ordered_json& j, int indent, std::string& out) {
    const std::string pad(std::size_t(indent + 2), ' '), close(std::size_t(indent), ' ');
    const bool flat = j.is_array() && std::none_of(j.begin(), j.end(), [](const auto& e) { return e.is_structured(); });
    if (j.is_object() && !j.empty()) {
        out += "{\n";
        std::size_t i = 0;
        for (const auto& [key, value] : j.items()) {
            out += pad + nlohmann::ordered_json(key).dump() + ": ";
            write_json(value, indent + 2, out);
            out += ++i < j.size() ? ",\n" : "\n";
        }
        out += close + "}";
    } else if (j.is_array() && !flat) {
        out += "[\n";
        for (std::size_t i = 0; i < j.size(); ++i) {
            out += pad;
            write_json(j[i], indent + 2, out);
            out += i + 1 < j.size() ? ",\n" : "\n";
        }
        out += close + "]";
    } else {
        std::string text = j.dump();
        if (flat) {  // "[1,2,3]" -> "[1, 2, 3]"
            std::string spaced;
            for (char c : text) spaced += c == ',' ? std::string(", ") : std::string(1, c);
            text = spaced;
        }
        out += text;
    }
}

}  // namespace

std::string default_preset(const volume::Volume& volume) {
    return volume.min_value <= -500.0 && volume.max_value >= 300.0 ? "ct-bone" : "generic";
}

std::filesystem::path default_output(const std::filesystem::path& volume_file) {
    std::string name = volume_file.filename().string();
    for (const char* suffix : {".gz", ".nii", ".nrrd", ".nhdr", ".mha", ".mhd", ".vdb", ".raw"}) {
        const std::string s = suffix;
        if (name.size() > s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0)
            name.resize(name.size() - s.size());
    }
    return name.empty() ? std::filesystem::path("volume.png") : std::filesystem::path(name + ".png");
}

std::string compose_scene(const QuickRequest& request, const volume::Volume& volume) {
    using json = nlohmann::ordered_json;
    const double lo = volume.min_value, hi = volume.max_value;
    const double min_spacing = std::min({volume.spacing.x, volume.spacing.y, volume.spacing.z});
    json render = {
        {"mode", scene::to_string(request.mode)}, {"width", 512}, {"height", 512}, {"background", {0, 0, 0, 1}}};
    json tf;
    const bool classified = request.mode == scene::Mode::dvr || request.mode == scene::Mode::iso;
    if (classified) {
        const std::string name = request.preset.value_or(default_preset(volume));
        const scene::Preset* preset = scene::preset_named(name);
        if (!preset) throw std::logic_error("compose_scene: unknown preset " + name);  // the CLI checks names
        const scene::TransferFunction resolved = scene::preset_transfer_function(*preset, lo, hi, min_spacing);
        json points = json::array();
        for (const auto& p : resolved.points) points.push_back({p.value, p.rgb.r, p.rgb.g, p.rgb.b, p.alpha});
        tf = {{"points", points}, {"opacity_unit", resolved.opacity_unit}};
        if (request.mode == scene::Mode::iso) {
            render["isosurfaces"] = json::array({{{"value", scene::preset_isovalue(*preset, lo, hi)}}});
        }
        render["shading"] = preset->shading == scene::Shading::phong ? "phong" : "none";
        if (preset->shading == scene::Shading::phong)
            render["phong"] = {{"ka", preset->phong.ka},
                               {"kd", preset->phong.kd},
                               {"ks", preset->phong.ks},
                               {"shininess", preset->phong.shininess}};
    } else {
        // A constant volume still needs lo < hi for the window.
        tf = {{"colormap", "gray"}, {"window", {lo, hi > lo ? hi : lo + 1.0}}};
    }
    const std::filesystem::path output = request.output.empty() ? default_output(request.volume_file) : request.output;
    json scene = {{"version", 1},
                  {"volume", {{"file", std::filesystem::absolute(request.volume_file).lexically_normal().string()}}},
                  {"transfer_function", tf},
                  {"camera", {{"frame", "auto"}, {"view", scene::to_string(request.view)}}},
                  {"render", render},
                  {"output", {{"path", output.string()}}}};
    std::string text;
    write_json(scene, 0, text);
    return text + "\n";
}

}  // namespace volcast::batch
