#pragma once
// A strict RFC 8259 JSON document that remembers where every value and key came from.
// nlohmann's parser cannot report positions of values, so we parse ourselves and keep the result as an
// nlohmann::json plus a tree of source locations that mirrors the text's values. Validation reads the json
// and asks the document where a pointer lives; a later patch step (`--set render.width=256`) calls set()
// before validation and labels what it changed, so errors in patched values name the patch instead of a
// line.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

namespace volcast::scene {

// Deep enough for any scene; shallow enough that the recursive parser cannot overflow the stack.
inline constexpr std::size_t kMaxJsonDepth = 256;

// Names echoed in messages (keys, enum values) are cut to this many characters, so that a hostile
// megabyte-long key yields a one-line message.
inline constexpr std::size_t kMaxShownChars = 60;

struct SourceLocation {
    std::size_t line = 1;    // 1-based; "\r\n", "\n" and a lone "\r" each end a line
    std::size_t column = 1;  // 1-based, counted in characters (UTF-8 code points; a tab is one)
    std::size_t offset = 0;  // 0-based byte offset into the text
};

class JsonDocument {
public:
    // Parses `text` strictly: no duplicate keys, comments, trailing commas or garbage, NaN/Infinity,
    // leading zeros, raw control characters, invalid UTF-8, lone surrogates or NUL (\u0000) in strings and
    // keys; nesting at most kMaxJsonDepth. A UTF-8 byte order mark at the start is skipped. Integers that
    // fit int64 stay integers, other numbers become doubles; a number beyond the double range is an error,
    // one too small for it is zero. Time and memory are linear in the text.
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
    // Removes the member or element at `pointer` (--unset); messages about what encloses it say `label`.
    // Throws InputError naming `label` when there is nothing there to remove.
    void remove(std::string_view pointer, std::string label);
    // Whether the value at `pointer` (or one enclosing it) was placed by set(): a value from the command
    // line rather than the text.
    bool is_patched(std::string_view pointer) const;
    // The label of the remove() that took the member at `pointer` away, if one did.
    std::optional<std::string> removed_by(std::string_view pointer) const;

private:
    // One parsed value. Locations are kept per value of the text rather than per JSON pointer string:
    // a pointer is as long as the path to its value, and storing one per value would make memory grow
    // with nesting depth times key length.
    struct Place {
        SourceLocation value;
        std::size_t first_element = 0;  // an array's elements: element_places_[first_element, + count)
        std::size_t element_count = 0;
    };
    struct Member {
        std::size_t place;   // index into places_
        SourceLocation key;  // where its key starts
    };
    struct MemberName {
        std::size_t object;  // index into places_
        std::string key;
        bool operator==(const MemberName&) const = default;
    };
    struct MemberNameHash {
        // 2^64 / golden ratio (Knuth's multiplicative hashing): spreads consecutive object indices over
        // all 64 bits, so members of neighbouring objects with the same key do not collide.
        static constexpr std::uint64_t kGoldenRatio64 = 0x9E3779B97F4A7C15ull;
        std::size_t operator()(const MemberName& name) const {
            return std::hash<std::string>{}(name.key) ^ (name.object * kGoldenRatio64);
        }
    };

    // The place of the parsed value at `pointer`, or nullopt when the text had none there or set() replaced
    // it (or an enclosing value). With `member`, also the key of the last reference token.
    std::optional<std::size_t> place_of(std::string_view pointer, const Member** member = nullptr) const;

    nlohmann::json root_;
    std::string origin_;
    std::vector<Place> places_;                // places_[0] is the root
    std::vector<std::size_t> element_places_;  // indices into places_, per array in order
    std::unordered_map<MemberName, Member, MemberNameHash> members_;
    std::unordered_map<std::string, std::string> labels_;   // pointer -> set() label
    std::unordered_map<std::string, std::string> removed_;  // pointer -> remove() label

    friend class JsonParser;
};

// JSON pointer building (RFC 6901): "~" becomes "~0" and "/" becomes "~1" in a key.
std::string pointer_append(std::string_view parent, std::string_view key);
std::string pointer_append(std::string_view parent, std::size_t index);

// `text` for a message: at most kMaxShownChars characters, then "..." when it was cut. Never splits a UTF-8
// sequence.
std::string shorten(std::string_view text);
// A JSON pointer for a message, each reference token shortened.
std::string shorten_pointer(std::string_view pointer);

}  // namespace volcast::scene
