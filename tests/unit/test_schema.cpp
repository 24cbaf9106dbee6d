// The JSON Schema of the scene format against the scenes volcast accepts: every bundled scene and golden
// case validates, and the mistakes an editor should flag (an unknown key, a misspelt mode, a string where
// a number goes) do not. The validator is a small one, of the keywords the schema uses.
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "scene/parse.h"
#include "scene/schema.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class Validator {
public:
    explicit Validator(json schema) : root_(std::move(schema)) {}

    // The first violation, as "pointer: keyword", or empty.
    std::string check(const json& value) const { return check(root_, value, ""); }

private:
    const json& resolve(const json& schema) const {
        if (!schema.contains("$ref")) return schema;
        const std::string ref = schema["$ref"];  // "#/$defs/name"
        return root_.at(json::json_pointer(ref.substr(1)));
    }

    static bool has_type(const json& v, const std::string& type) {
        if (type == "object") return v.is_object();
        if (type == "array") return v.is_array();
        if (type == "string") return v.is_string();
        if (type == "integer")
            return v.is_number_integer() || (v.is_number_float() && v.get<double>() == std::floor(v.get<double>()));
        if (type == "number") return v.is_number();
        if (type == "boolean") return v.is_boolean();
        return false;
    }

    std::string check(const json& schema_ref, const json& v, const std::string& at) const {
        const json& schema = resolve(schema_ref);
        auto fail = [&](const std::string& keyword) { return (at.empty() ? "/" : at) + ": " + keyword; };
        if (schema.contains("type") && !has_type(v, schema["type"])) return fail("type");
        if (schema.contains("const") && v != schema["const"]) return fail("const");
        if (schema.contains("enum") &&
            std::find(schema["enum"].begin(), schema["enum"].end(), v) == schema["enum"].end())
            return fail("enum");
        if (schema.contains("oneOf")) {
            int matched = 0;
            for (const auto& option : schema["oneOf"]) matched += check(option, v, at).empty() ? 1 : 0;
            if (matched != 1) return fail("oneOf");
        }
        if (v.is_number()) {
            const double x = v.get<double>();
            if (schema.contains("minimum") && x < schema["minimum"].get<double>()) return fail("minimum");
            if (schema.contains("maximum") && x > schema["maximum"].get<double>()) return fail("maximum");
            if (schema.contains("exclusiveMinimum") && x <= schema["exclusiveMinimum"].get<double>())
                return fail("exclusiveMinimum");
            if (schema.contains("exclusiveMaximum") && x >= schema["exclusiveMaximum"].get<double>())
                return fail("exclusiveMaximum");
        }
        if (v.is_string()) {
            const std::string text = v;
            if (schema.contains("minLength") && text.size() < schema["minLength"].get<std::size_t>())
                return fail("minLength");
            if (schema.contains("pattern") &&
                !std::regex_search(text, std::regex(schema["pattern"].get<std::string>())))
                return fail("pattern");
        }
        if (v.is_array()) {
            if (schema.contains("minItems") && v.size() < schema["minItems"].get<std::size_t>())
                return fail("minItems");
            if (schema.contains("maxItems") && v.size() > schema["maxItems"].get<std::size_t>())
                return fail("maxItems");
            if (schema.value("uniqueItems", false) && std::set<json>(v.begin(), v.end()).size() != v.size())
                return fail("uniqueItems");
            if (schema.contains("items"))
                for (std::size_t i = 0; i < v.size(); ++i)
                    if (auto e = check(schema["items"], v[i], at + "/" + std::to_string(i)); !e.empty()) return e;
        }
        if (v.is_object()) {
            for (const auto& key : schema.value("required", json::array()))
                if (!v.contains(key.get<std::string>())) return fail("required " + key.get<std::string>());
            const json properties = schema.value("properties", json::object());
            for (const auto& [key, member] : v.items()) {
                if (!properties.contains(key)) {
                    if (!schema.value("additionalProperties", true)) return fail("additionalProperties " + key);
                    continue;
                }
                if (auto e = check(properties[key], member, at + "/" + key); !e.empty()) return e;
            }
        }
        return "";
    }

    json root_;
};

json read_json(const fs::path& file) {
    std::ifstream in(file);
    std::stringstream text;
    text << in.rdbuf();
    return json::parse(text.str());
}

Validator schema_validator() { return Validator(json::parse(volcast::scene::scene_schema())); }

TEST(Schema, EveryBundledSceneAndGoldenCaseValidates) {
    const Validator validator = schema_validator();
    std::size_t checked = 0;
    for (const fs::path& folder : {fs::path(VOLCAST_SOURCE) / "scenes", fs::path(VOLCAST_SOURCE) / "tests/golden"})
        for (const auto& entry : fs::recursive_directory_iterator(folder)) {
            if (entry.path().extension() != ".json" || entry.path().filename() == "tolerance.json") continue;
            SCOPED_TRACE(entry.path().string());
            const json scene = read_json(entry.path());
            EXPECT_EQ(validator.check(scene), "");
            // And volcast itself takes the scene with a "$schema" key, as an editor writes it.
            json with_schema = scene;
            with_schema["$schema"] = "scene.schema.json";
            EXPECT_NO_THROW((void)volcast::scene::parse_scene(with_schema.dump(), entry.path()));
            ++checked;
        }
    EXPECT_GE(checked, 15u);
}

TEST(Schema, FlagsWhatAnEditorShould) {
    const Validator validator = schema_validator();
    const json good = json::parse(R"({"$schema": "scene.schema.json",
      "volume": {"procedural": "blobs", "dims": [8, 8, 8]}, "transfer_function": {"preset": "ct-bone"},
      "camera": {"frame": "auto", "view": "left"}, "render": {"mode": "dvr", "aovs": ["Z", "T"]},
      "output": {"path": "a.png", "pixel_type": "uint16"}, "animation": {"frames": 3, "interpolation": "orbit"}})");
    EXPECT_EQ(validator.check(good), "");
    auto broken = [&](const std::string& pointer, const json& value) {
        json scene = good;
        scene[json::json_pointer(pointer)] = value;
        return validator.check(scene);
    };
    EXPECT_EQ(broken("/render/mdoe", "dvr"), "/render: additionalProperties mdoe");
    EXPECT_EQ(broken("/render/mode", "dvrr"), "/render/mode: enum");
    EXPECT_EQ(broken("/render/width", "512"), "/render/width: type");
    EXPECT_EQ(broken("/render/width", 0), "/render/width: minimum");
    EXPECT_EQ(broken("/camera/view", "sideways"), "/camera/view: enum");
    EXPECT_EQ(broken("/output/path", "a.tiff"), "/output/path: pattern");
    EXPECT_EQ(broken("/render/aovs", json::array({"Z", "Z"})), "/render/aovs: uniqueItems");
    EXPECT_EQ(broken("/render/adaptive_steps", true), "");
    EXPECT_EQ(broken("/render/adaptive_steps", 1), "/render/adaptive_steps: type");
    EXPECT_EQ(broken("/output/compression", "piz"), "");
    EXPECT_EQ(broken("/output/compression", "dwaa"), "/output/compression: enum");
    EXPECT_EQ(broken("/transfer_function/window", json::object({{"level", 1}})), "/transfer_function/window: oneOf");
}

}  // namespace
