#pragma once
// A strict RFC 8259 JSON document that remembers where every value and key came from.
// nlohmann's parser cannot report positions of values, so we parse ourselves and keep the result as an
// nlohmann::json plus a map from JSON pointer to source location. Validation reads the json and asks the
// document where a pointer lives; a later patch step (`--set render.width=256`) calls set() before validation
// and labels what it changed, so errors in patched values name the patch instead of a line.
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

#include <nlohmann/json.hpp>

namespace volcast::scene {

// Deep enough for any scene; shallow enough that the recursive parser cannot overflow the stack.
inline constexpr std::size_t kMaxJsonDepth = 256;

struct SourceLocation {
    std::size_t line = 1;     // 1-based
    std::size_t column = 1;   // 1-based, counted in characters (UTF-8 code points; a tab is one)
    std::size_t offset = 0;   // 0-based byte offset into the text
};

class JsonDocument {
public:
    // Parses `text` strictly: no duplicate keys, comments, trailing commas or garbage, NaN/Infinity,
    // leading zeros, raw control characters, invalid UTF-8 or lone surrogates; nesting at most
    // kMaxJsonDepth. A UTF-8 byte order mark at the start is skipped. Integers that fit int64 stay
    // integers, other numbers become doubles; a number beyond the double range is an error.
    // Throws InputError "ORIGIN:LINE:COL: malformed JSON: WHAT (byte offset N)".
    static JsonDocument parse(std::string_view text, std::string origin);

    const nlohmann::json& root() const { return root_; }
    const std::string& origin() const { return origin_; }

    // The value at `pointer` ("" is the root), or nullptr when there is none.
    const nlohmann::json* find(std::string_view pointer) const;

    // Where the value at `pointer` starts in the text; empty for values that set() placed.
    std::optional<SourceLocation> location(std::string_view pointer) const;
    // Where the key naming the member at `pointer` starts (its opening quote); empty for array elements,
    // the root, and members that set() placed.
    std::optional<SourceLocation> key_location(std::string_view pointer) const;

    // The prefix for a message about `pointer`: "ORIGIN:LINE:COL", or the label given to set() when the
    // value (or an enclosing one) was patched, or the nearest enclosing value's location otherwise.
    std::string where(std::string_view pointer) const;
    // The same for the key naming the member at `pointer`, falling back to where(pointer).
    std::string where_key(std::string_view pointer) const;

    // Replaces (or creates) the value at `pointer`. Missing enclosing objects are created; an array index
    // may name an existing element or one past the end ("-" appends). Locations inside the replaced value
    // are forgotten; messages about it and its children say `label` (e.g. "--set render.width=256").
    // Throws InputError naming `label` when the pointer is malformed or passes through a non-container.
    void set(std::string_view pointer, nlohmann::json value, std::string label);

private:
    nlohmann::json root_;
    std::string origin_;
    std::unordered_map<std::string, SourceLocation> values_;   // pointer -> where the value starts
    std::unordered_map<std::string, SourceLocation> keys_;     // pointer -> where its key starts
    std::unordered_map<std::string, std::string> labels_;      // pointer -> set() label

    friend class JsonParser;
};

// JSON pointer building (RFC 6901): "~" becomes "~0" and "/" becomes "~1" in a key.
std::string pointer_append(std::string_view parent, std::string_view key);
std::string pointer_append(std::string_view parent, std::size_t index);

}  // namespace volcast::scene
