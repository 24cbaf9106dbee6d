#pragma once
// The reader layer under the scene schema (parse.cpp): typed access to a JSON document's values that
// fails with the value's (or key's) file:line:col and JSON pointer, objects whose every key must be
// consumed, and the words messages use. Knows JSON and locations; knows nothing of scenes.
#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/suggest.h"
#include "scene/json_document.h"

namespace volcast::scene::reader {

using nlohmann::json;

// ---------------------------------------------------------------------------------------------------------
// Words for messages

// The shortest form that reads back as the same double; plain digits where they stay short ("2000000",
// not "2e+06"), scientific only for the very large and very small, with the exponent as JSON would write
// it ("1e15", "1e-9", not "1e+15", "1e-09").
inline std::string format_number(double value) {
    char buffer[400];
    double magnitude = std::abs(value);
    bool plain = magnitude == 0 || (magnitude >= 1e-4 && magnitude < 1e15);
    auto [end, ec] = plain ? std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed)
                           : std::to_chars(buffer, buffer + sizeof buffer, value);
    if (ec != std::errc()) return std::to_string(value);
    std::string text(buffer, end);
    if (auto e = text.find('e'); e != std::string::npos) {
        std::size_t digits = e + 1;
        if (text[digits] == '+') text.erase(digits, 1);
        if (text[digits] == '-') ++digits;
        while (digits + 1 < text.size() && text[digits] == '0') text.erase(digits, 1);
    }
    return text;
}

// A name from the scene for a message, in quotes and cut to kMaxShownChars characters.
inline std::string in_quotes(std::string_view text) { return "\"" + shorten(text) + "\""; }

// What a value is, for "expected X, got Y".
inline std::string describe(const json& value) {
    switch (value.type()) {
        case json::value_t::object:
            return "an object";
        case json::value_t::array:
            return "an array";
        case json::value_t::string: {
            // Long strings are cut: the message should point at the value, not repeat it.
            json shown = shorten(value.get_ref<const std::string&>());
            return "the string " + shown.dump(-1, ' ', false, json::error_handler_t::replace);
        }
        case json::value_t::boolean:
            return value.get<bool>() ? "true" : "false";
        case json::value_t::null:
            return "null";
        default:
            return "the number " + value.dump();
    }
}

inline std::string list_of(std::span<const std::string_view> names) {
    std::string out;
    for (std::string_view name : names) out += (out.empty() ? "" : ", ") + in_quotes(name);
    return out;
}

// ---------------------------------------------------------------------------------------------------------
// The reader layer

// A value in the document with its pointer; the typed getters throw InputError at its location.
class Node {
public:
    Node(const JsonDocument& document, std::string pointer, const json& value)
        : document_(&document), pointer_(std::move(pointer)), value_(&value) {}

    const json& value() const { return *value_; }
    const std::string& pointer() const { return pointer_; }
    const JsonDocument& document() const { return *document_; }

    // "FILE:LINE:COL: /pointer: what"; the root reads as "/".
    [[noreturn]] void fail(const std::string& what) const { fail_at(document_->where(pointer_), what); }
    [[noreturn]] void fail_at_key(const std::string& what) const { fail_at(document_->where_key(pointer_), what); }
    // A missing member's message: at this node, or at the --unset that removed it.
    [[noreturn]] void fail_missing(std::string_view key, const std::string& what) const {
        const auto unset = document_->removed_by(pointer_append(pointer_, key));
        fail_at(unset ? *unset : document_->where(pointer_), what);
    }

    Node element(std::size_t index) const {
        return Node(*document_, pointer_append(pointer_, index), (*value_)[index]);
    }

    double number() const {
        if (!value_->is_number()) fail("expected a number, got " + describe(*value_));
        double number = value_->get<double>();
        if (!std::isfinite(number)) fail("expected a finite number");
        return number;
    }

    bool boolean() const {
        if (!value_->is_boolean()) fail("expected true or false, got " + describe(*value_));
        return value_->get<bool>();
    }

    // JSON has one number type, so 2.0 is accepted as the integer 2; 1.5 is not.
    std::int64_t integer() const {
        if (value_->is_number_integer() && !value_->is_number_unsigned()) return value_->get<std::int64_t>();
        if (value_->is_number_unsigned()) {
            auto number = value_->get<std::uint64_t>();
            if (number <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
                return static_cast<std::int64_t>(number);
            }
        } else if (value_->is_number_float()) {
            double number = value_->get<double>();
            // 2^63 is the first double outside int64; the comparison keeps the cast defined.
            if (std::isfinite(number) && std::floor(number) == number && std::abs(number) < 9.2233720368547758e18) {
                return static_cast<std::int64_t>(number);
            }
        }
        fail("expected an integer, got " + describe(*value_));
    }

    std::int64_t integer_in(std::int64_t lo, std::int64_t hi) const {
        std::int64_t number = integer();
        if (number < lo || number > hi) {
            fail("must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (got " +
                 std::to_string(number) + ")");
        }
        return number;
    }

    double positive() const {
        double number = this->number();
        if (!(number > 0)) fail("must be > 0 (got " + format_number(number) + ")");
        return number;
    }

    // A number in [lo, hi]; `what` names it in the message ("spacing must be in [1e-9, 1e9] (got 0)").
    double number_in(double lo, double hi, const std::string& what) const {
        double number = this->number();
        if (!(number >= lo && number <= hi)) {
            fail(what + " must be in [" + format_number(lo) + ", " + format_number(hi) + "] (got " +
                 format_number(number) + ")");
        }
        return number;
    }

    bool is_string() const { return value_->is_string(); }

    std::string string() const {
        if (!value_->is_string()) fail("expected a string, got " + describe(*value_));
        return value_->get<std::string>();
    }

    std::string nonempty_string() const {
        std::string text = string();
        if (text.empty()) fail("must not be empty");
        return text;
    }

    // An array of exactly `count` elements.
    std::size_t array(std::size_t count, const char* of) const {
        if (!value_->is_array())
            fail("expected an array of " + std::to_string(count) + " " + of + ", got " + describe(*value_));
        if (value_->size() != count) {
            fail("expected an array of " + std::to_string(count) + " " + of + ", got " +
                 std::to_string(value_->size()) + " element" + (value_->size() == 1 ? "" : "s"));
        }
        return count;
    }

    glm::dvec3 vec3() const {
        array(3, "numbers");
        return {element(0).number(), element(1).number(), element(2).number()};
    }

    // Three numbers, each in [-bound, bound]; `what` names a component in the message.
    glm::dvec3 vec3_within(double bound, const std::string& what) const {
        array(3, "numbers");
        glm::dvec3 out;
        for (int i = 0; i < 3; ++i) out[i] = element(static_cast<std::size_t>(i)).number_in(-bound, bound, what);
        return out;
    }

private:
    [[noreturn]] void fail_at(const std::string& where, const std::string& what) const {
        throw SceneError(where, shorten_pointer(pointer_), what);
    }

    const JsonDocument* document_;
    std::string pointer_;
    const json* value_;
};

// An object with a fixed set of allowed keys. Construction reports the first unknown key (in the order of
// the text) with a did-you-mean hint; getters mark keys consumed; finish() reports any key present that
// the schema path taken did not read (e.g. "endian" on a procedural volume).
class ObjectReader {
public:
    ObjectReader(Node node, std::initializer_list<std::string_view> allowed)
        : node_(std::move(node)), allowed_(allowed) {
        if (!node_.value().is_object()) node_.fail("expected an object, got " + describe(node_.value()));
        std::optional<Node> first_unknown;
        std::size_t first_offset = std::numeric_limits<std::size_t>::max();
        for (const auto& [key, value] : node_.value().items()) {
            if (std::find(allowed_.begin(), allowed_.end(), key) != allowed_.end()) continue;
            Node member = member_node(key);
            auto at = node_.document().key_location(member.pointer());
            std::size_t offset = at ? at->offset : 0;
            if (!first_unknown || offset < first_offset) {
                first_unknown = member;
                first_offset = offset;
            }
        }
        if (first_unknown) {
            std::string key = unescaped(first_unknown->pointer());
            auto hint = closest(key, allowed_);
            first_unknown->fail_at_key(
                "unknown key " + in_quotes(key) +
                (hint ? " (did you mean " + in_quotes(*hint) + "?)" : "; known keys here: " + list_of(allowed_)));
        }
    }

    const Node& node() const { return node_; }
    [[noreturn]] void fail(const std::string& what) const { node_.fail(what); }

    bool has(std::string_view key) const { return node_.value().contains(key); }

    std::optional<Node> optional(std::string_view key) {
        if (!has(key)) return std::nullopt;
        consumed_.emplace_back(key);
        return member_node(key);
    }

    // A missing key is reported at the enclosing object; `why` explains when the need is conditional.
    Node required(std::string_view key, const std::string& why = "") {
        if (!has(key))
            node_.fail_missing(key, "missing required key " + in_quotes(key) + (why.empty() ? "" : " (" + why + ")"));
        return *optional(key);
    }

    // A key that is allowed in general but wrong in this case, reported at the key.
    void reject(std::string_view key, const std::string& why) const {
        if (has(key)) member_node(key).fail_at_key(in_quotes(key) + " is not allowed here: " + why);
    }

    void finish() const {
        for (const auto& [key, value] : node_.value().items()) {
            if (std::find(consumed_.begin(), consumed_.end(), key) == consumed_.end()) {
                member_node(key).fail_at_key("key " + in_quotes(key) + " does not apply here");
            }
        }
    }

private:
    Node member_node(std::string_view key) const {
        return Node(node_.document(), pointer_append(node_.pointer(), key), node_.value().at(std::string(key)));
    }

    // The last reference token of a pointer, with ~1 and ~0 undone.
    static std::string unescaped(const std::string& pointer) {
        std::string token = pointer.substr(pointer.rfind('/') + 1);
        std::string out;
        for (std::size_t i = 0; i < token.size(); ++i) {
            if (token[i] == '~' && i + 1 < token.size()) {
                out += token[++i] == '0' ? '~' : '/';
            } else {
                out += token[i];
            }
        }
        return out;
    }

    Node node_;
    std::vector<std::string_view> allowed_;
    std::vector<std::string> consumed_;
};

// A string that must be one of a few names, mapped to an enum past the parser.
template <class E>
struct Named {
    std::string_view name;
    E value;
};

template <class E, std::size_t N>
E choice(const Node& node, const std::array<Named<E>, N>& names, const char* what) {
    std::string text = node.string();
    std::array<std::string_view, N> candidates;
    for (std::size_t i = 0; i < N; ++i) {
        if (names[i].name == text) return names[i].value;
        candidates[i] = names[i].name;
    }
    auto hint = closest(text, candidates);
    node.fail(std::string("unknown ") + what + " " + in_quotes(text) +
              (hint ? " (did you mean " + in_quotes(*hint) + "?)" : "") + "; expected one of " + list_of(candidates));
}

}  // namespace volcast::scene::reader
