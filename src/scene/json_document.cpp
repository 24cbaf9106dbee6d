#include "scene/json_document.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <vector>

#include "core/error.h"
#include "core/text.h"

namespace volcast::scene {

namespace {

using nlohmann::json;

bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_whitespace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }  // RFC 8259 ws

// How a character appears in a message: 'x' when printable ASCII, U+XXXX or byte 0xNN otherwise.
std::string describe_byte(char c) {
    auto byte = static_cast<unsigned char>(c);
    char buffer[16];
    if (byte >= 0x20 && byte < 0x7F) {
        std::snprintf(buffer, sizeof buffer, "'%c'", c);
    } else if (byte < 0x80) {
        std::snprintf(buffer, sizeof buffer, "U+%04X", byte);
    } else {
        std::snprintf(buffer, sizeof buffer, "byte 0x%02X", byte);
    }
    return buffer;
}

void append_utf8(std::string& out, std::uint32_t code_point) {
    if (code_point < 0x80) {
        out += static_cast<char>(code_point);
    } else if (code_point < 0x800) {
        out += static_cast<char>(0xC0 | (code_point >> 6));
        out += static_cast<char>(0x80 | (code_point & 0x3F));
    } else if (code_point < 0x10000) {
        out += static_cast<char>(0xE0 | (code_point >> 12));
        out += static_cast<char>(0x80 | ((code_point >> 6) & 0x3F));
        out += static_cast<char>(0x80 | (code_point & 0x3F));
    } else {
        out += static_cast<char>(0xF0 | (code_point >> 18));
        out += static_cast<char>(0x80 | ((code_point >> 12) & 0x3F));
        out += static_cast<char>(0x80 | ((code_point >> 6) & 0x3F));
        out += static_cast<char>(0x80 | (code_point & 0x3F));
    }
}

// Splits a JSON pointer into unescaped reference tokens; nullopt when it is malformed.
std::optional<std::vector<std::string>> split_pointer(std::string_view pointer) {
    std::vector<std::string> tokens;
    if (pointer.empty()) return tokens;
    if (pointer.front() != '/') return std::nullopt;
    std::size_t pos = 1;
    while (true) {
        std::size_t end = std::min(pointer.find('/', pos), pointer.size());
        std::string token;
        for (std::size_t i = pos; i < end; ++i) {
            if (pointer[i] != '~') {
                token += pointer[i];
            } else if (i + 1 < end && (pointer[i + 1] == '0' || pointer[i + 1] == '1')) {
                token += pointer[++i] == '0' ? '~' : '/';
            } else {
                return std::nullopt;
            }
        }
        tokens.push_back(std::move(token));
        if (end == pointer.size()) return tokens;
        pos = end + 1;
    }
}

// An array index token per RFC 6901: "0" or digits without a leading zero.
std::optional<std::size_t> parse_index(const std::string& token) {
    if (token.empty() || (token.size() > 1 && token[0] == '0')) return std::nullopt;
    std::size_t index = 0;
    auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), index);
    if (ec != std::errc() || end != token.data() + token.size()) return std::nullopt;
    return index;
}

std::string parent_of(std::string_view pointer) {
    return std::string(pointer.substr(0, pointer.rfind('/') == std::string_view::npos ? 0 : pointer.rfind('/')));
}

// Whether `pointer` names `ancestor` or a value inside it.
bool is_within(std::string_view pointer, std::string_view ancestor) {
    return pointer.starts_with(ancestor) && (pointer.size() == ancestor.size() || pointer[ancestor.size()] == '/');
}

std::string format_location(const std::string& origin, const SourceLocation& at) {
    return origin + ":" + std::to_string(at.line) + ":" + std::to_string(at.column);
}

}  // namespace

// Line and column of byte offsets, for offsets asked in increasing order (as the parser meets values):
// each call scans only the text since the previous one, so locating every value of the text is linear in
// its length even when it is all one line. An earlier offset (an error about where a number started)
// rescans from the start, which happens once per parse at most.
class LineCounter {
public:
    explicit LineCounter(std::string_view text) : text_(text) {}

    SourceLocation locate(std::size_t offset) {
        offset = std::min(offset, text_.size());
        if (offset < at_.offset) at_ = SourceLocation{};
        for (std::size_t i = at_.offset; i < offset; ++i) {
            char c = text_[i];
            // "\r\n" is one break, at its '\n'; a lone '\r' (classic Mac OS) is one too.
            if (c == '\n' || (c == '\r' && (i + 1 == text_.size() || text_[i + 1] != '\n'))) {
                ++at_.line;
                at_.column = 1;
            } else if (!is_utf8_continuation(static_cast<unsigned char>(c))) {
                ++at_.column;
            }
        }
        at_.offset = offset;
        return at_;
    }

private:
    std::string_view text_;
    SourceLocation at_;  // of the last offset located
};

// Recursive descent over the text, depth-limited by kMaxJsonDepth. Records where every value and key
// starts, in a tree of places that mirrors the values (JsonDocument::places_).
class JsonParser {
public:
    JsonParser(std::string_view text, JsonDocument& document) : text_(text), document_(document), lines_(text) {}

    void run() {
        // RFC 8259 section 8.1 lets a parser ignore a byte order mark; editors on Windows like to write one.
        if (text_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;
        skip_whitespace();
        if (at_end()) fail(pos_, "empty document, expected a JSON value");
        document_.root_ = parse_value(0);
        skip_whitespace();
        if (!at_end()) fail(pos_, "unexpected " + describe_byte(peek()) + " after the JSON value");
    }

private:
    std::string_view text_;
    JsonDocument& document_;
    LineCounter lines_;
    std::size_t pos_ = 0;
    std::vector<std::size_t> elements_;  // element places of the arrays being parsed, innermost last

    bool at_end() const { return pos_ >= text_.size(); }
    char peek() const { return text_[pos_]; }

    [[noreturn]] void fail(std::size_t offset, const std::string& what) {
        throw InputError(format_location(document_.origin_, lines_.locate(offset)) + ": malformed JSON: " + what +
                         " (byte offset " + std::to_string(offset) + ")");
    }

    void skip_whitespace() {
        while (!at_end() && is_whitespace(peek())) ++pos_;
    }

    void expect_more(const char* expected) {
        if (at_end()) fail(pos_, std::string("unexpected end of input, expected ") + expected);
    }

    // Parses the value at pos_ into a new place, whose index is places_.size() on entry.
    json parse_value(std::size_t depth) {
        expect_more("a JSON value");
        std::size_t place = document_.places_.size();
        document_.places_.push_back({lines_.locate(pos_)});
        char c = peek();
        switch (c) {
            case '{':
                return parse_object(place, depth + 1);
            case '[':
                return parse_array(place, depth + 1);
            case '"':
                return json(parse_string());
            case 't':
                return parse_literal("true", json(true));
            case 'f':
                return parse_literal("false", json(false));
            case 'n':
                return parse_literal("null", json(nullptr));
            default:
                break;
        }
        if (c == '-' || is_digit(c)) return parse_number();
        if (text_.substr(pos_, 3) == "NaN") fail(pos_, "NaN is not valid JSON");
        if (text_.substr(pos_, 8) == "Infinity") fail(pos_, "Infinity is not valid JSON");
        if (c == '\'') fail(pos_, "strings must be in double quotes");
        if (c == '/') fail(pos_, "comments are not allowed in JSON");
        fail(pos_, "unexpected " + describe_byte(c) + ", expected a JSON value");
    }

    json parse_literal(std::string_view word, json value) {
        if (text_.substr(pos_, word.size()) != word) {
            fail(pos_, "invalid literal, expected \"" + std::string(word) + "\"");
        }
        pos_ += word.size();
        return value;
    }

    void check_depth(std::size_t depth) {
        if (depth > kMaxJsonDepth) {
            fail(pos_, "nesting deeper than " + std::to_string(kMaxJsonDepth) + " levels");
        }
    }

    json parse_object(std::size_t place, std::size_t depth) {
        check_depth(depth);
        ++pos_;  // '{'
        json object = json::object();
        skip_whitespace();
        expect_more("a key or '}'");
        if (peek() == '}') {
            ++pos_;
            return object;
        }
        while (true) {
            skip_whitespace();
            expect_more("a key in double quotes");
            if (peek() == '}') fail(pos_, "trailing comma before '}'");
            if (peek() != '"') {
                fail(pos_, "unexpected " + describe_byte(peek()) + ", expected a key in double quotes");
            }
            std::size_t key_offset = pos_;
            SourceLocation key_at = lines_.locate(key_offset);
            std::string key = parse_string();
            JsonDocument::MemberName name{place, key};
            if (auto first = document_.members_.find(name); first != document_.members_.end()) {
                fail(key_offset, "duplicate key \"" + shorten(key) + "\", first defined at line " +
                                     std::to_string(first->second.key.line) + ", column " +
                                     std::to_string(first->second.key.column));
            }
            skip_whitespace();
            expect_more("':'");
            if (peek() != ':') fail(pos_, "unexpected " + describe_byte(peek()) + ", expected ':' after the key");
            ++pos_;
            skip_whitespace();
            document_.members_.emplace(std::move(name), JsonDocument::Member{document_.places_.size(), key_at});
            object[std::move(key)] = parse_value(depth);
            skip_whitespace();
            expect_more("',' or '}'");
            if (peek() == '}') {
                ++pos_;
                return object;
            }
            if (peek() != ',') fail(pos_, "unexpected " + describe_byte(peek()) + ", expected ',' or '}'");
            ++pos_;
        }
    }

    json parse_array(std::size_t place, std::size_t depth) {
        check_depth(depth);
        ++pos_;  // '['
        json array = json::array();
        skip_whitespace();
        expect_more("a JSON value or ']'");
        if (peek() == ']') {
            ++pos_;
            return array;
        }
        // Element places are collected on a stack shared by the enclosing arrays, then moved to the end of
        // element_places_ in one run, so each array's elements are contiguous there.
        std::size_t stack_size = elements_.size();
        while (true) {
            skip_whitespace();
            expect_more("a JSON value");
            if (peek() == ']') fail(pos_, "trailing comma before ']'");
            elements_.push_back(document_.places_.size());
            array.push_back(parse_value(depth));
            skip_whitespace();
            expect_more("',' or ']'");
            if (peek() == ']') {
                ++pos_;
                auto& all = document_.element_places_;
                document_.places_[place].first_element = all.size();
                document_.places_[place].element_count = elements_.size() - stack_size;
                all.insert(all.end(), elements_.begin() + static_cast<std::ptrdiff_t>(stack_size), elements_.end());
                elements_.resize(stack_size);
                return array;
            }
            if (peek() != ',') fail(pos_, "unexpected " + describe_byte(peek()) + ", expected ',' or ']'");
            ++pos_;
        }
    }

    std::uint32_t parse_hex4() {
        std::size_t start = pos_;
        if (text_.size() - pos_ < 4) fail(start, "incomplete \\u escape, expected 4 hex digits");
        std::uint32_t value = 0;
        auto [end, ec] = std::from_chars(text_.data() + pos_, text_.data() + pos_ + 4, value, 16);
        if (ec != std::errc() || end != text_.data() + pos_ + 4) {
            fail(start, "invalid \\u escape, expected 4 hex digits");
        }
        pos_ += 4;
        return value;
    }

    // One code point of raw UTF-8, validated (no overlong forms, no surrogates, at most U+10FFFF).
    void copy_utf8(std::string& out) {
        std::size_t start = pos_;
        auto lead = static_cast<unsigned char>(text_[pos_]);
        std::size_t length = 0;
        std::uint32_t code_point = 0;
        std::uint32_t minimum = 0;
        if (lead >= 0xC2 && lead <= 0xDF) {
            length = 2, code_point = lead & 0x1F, minimum = 0x80;
        } else if (lead >= 0xE0 && lead <= 0xEF) {
            length = 3, code_point = lead & 0x0F, minimum = 0x800;
        } else if (lead >= 0xF0 && lead <= 0xF4) {
            length = 4, code_point = lead & 0x07, minimum = 0x10000;
        } else {
            fail(start, "invalid UTF-8 (" + describe_byte(text_[pos_]) + ")");
        }
        if (text_.size() - pos_ < length) fail(start, "invalid UTF-8 (truncated sequence)");
        for (std::size_t i = 1; i < length; ++i) {
            auto byte = static_cast<unsigned char>(text_[pos_ + i]);
            if (!is_utf8_continuation(byte)) fail(start, "invalid UTF-8 (" + describe_byte(text_[pos_ + i]) + ")");
            code_point = (code_point << 6) | (byte & 0x3F);
        }
        if (code_point < minimum || code_point > 0x10FFFF || (code_point >= 0xD800 && code_point <= 0xDFFF)) {
            fail(start, "invalid UTF-8 (overlong, surrogate or out-of-range sequence)");
        }
        out.append(text_.substr(pos_, length));
        pos_ += length;
    }

    std::string parse_string() {
        std::size_t start = pos_;
        ++pos_;  // opening '"'
        std::string out;
        while (true) {
            if (at_end()) fail(pos_, "unexpected end of input inside a string");
            char c = peek();
            auto byte = static_cast<unsigned char>(c);
            if (c == '"') {
                ++pos_;
                return out;
            }
            if (byte < 0x20) fail(pos_, "unescaped control character " + describe_byte(c) + " in a string");
            if (byte >= 0x80) {
                copy_utf8(out);
                continue;
            }
            if (c != '\\') {
                out += c;
                ++pos_;
                continue;
            }
            std::size_t escape_start = pos_;
            ++pos_;
            if (at_end()) fail(pos_, "unexpected end of input inside a string");
            char e = peek();
            ++pos_;
            switch (e) {
                case '"':
                    out += '"';
                    break;
                case '\\':
                    out += '\\';
                    break;
                case '/':
                    out += '/';
                    break;
                case 'b':
                    out += '\b';
                    break;
                case 'f':
                    out += '\f';
                    break;
                case 'n':
                    out += '\n';
                    break;
                case 'r':
                    out += '\r';
                    break;
                case 't':
                    out += '\t';
                    break;
                case 'u': {
                    std::uint32_t unit = parse_hex4();
                    if (unit >= 0xDC00 && unit <= 0xDFFF) fail(escape_start, "lone low surrogate in \\u escape");
                    if (unit >= 0xD800 && unit <= 0xDBFF) {
                        // UTF-16 surrogate pair (RFC 8259 section 7): a high half must be followed by a low half.
                        if (text_.substr(pos_, 2) != "\\u") fail(escape_start, "lone high surrogate in \\u escape");
                        pos_ += 2;
                        std::uint32_t low = parse_hex4();
                        if (low < 0xDC00 || low > 0xDFFF) fail(escape_start, "lone high surrogate in \\u escape");
                        unit = 0x10000 + ((unit - 0xD800) << 10) + (low - 0xDC00);
                    }
                    // Paths end at a NUL in the C APIs below us: "nul\u0000.exr" would write "nul".
                    if (unit == 0) fail(start, "NUL character (\\u0000) in a string");
                    append_utf8(out, unit);
                    break;
                }
                default:
                    fail(escape_start, "invalid escape \\" + std::string(1, e) + " in a string");
            }
        }
    }

    json parse_number() {
        std::size_t start = pos_;
        bool negative = false;
        if (peek() == '-') {
            negative = true;
            ++pos_;
            if (text_.substr(pos_, 8) == "Infinity") fail(start, "-Infinity is not valid JSON");
            if (at_end() || !is_digit(peek())) fail(pos_, "expected a digit after '-'");
        }
        std::size_t int_start = pos_;
        if (peek() == '0') {
            ++pos_;
            if (!at_end() && is_digit(peek())) fail(start, "leading zeros are not allowed in numbers");
        } else {
            while (!at_end() && is_digit(peek())) ++pos_;
        }
        std::size_t int_end = pos_;
        std::size_t fraction_start = pos_, fraction_end = pos_;
        bool is_integer = true;
        if (!at_end() && peek() == '.') {
            is_integer = false;
            ++pos_;
            if (at_end() || !is_digit(peek())) fail(pos_, "expected a digit after the decimal point");
            fraction_start = pos_;
            while (!at_end() && is_digit(peek())) ++pos_;
            fraction_end = pos_;
        }
        long long exponent = 0;
        if (!at_end() && (peek() == 'e' || peek() == 'E')) {
            is_integer = false;
            ++pos_;
            bool exponent_negative = false;
            if (!at_end() && (peek() == '+' || peek() == '-')) exponent_negative = text_[pos_++] == '-';
            if (at_end() || !is_digit(peek())) fail(pos_, "expected a digit in the exponent");
            while (!at_end() && is_digit(peek())) {
                exponent = std::min<long long>(exponent * 10 + (peek() - '0'), 1'000'000'000);
                ++pos_;
            }
            if (exponent_negative) exponent = -exponent;
        }
        std::string_view literal = text_.substr(start, pos_ - start);
        if (is_integer) {
            std::int64_t value = 0;
            auto [end, ec] = std::from_chars(literal.data(), literal.data() + literal.size(), value);
            if (ec == std::errc() && end == literal.data() + literal.size()) return json(value);
        }
        double value = 0;
        auto [end, ec] = std::from_chars(literal.data(), literal.data() + literal.size(), value);
        if (ec == std::errc::result_out_of_range) {
            // Out of range is either overflow (an error) or underflow (the nearest double is zero); from_chars
            // leaves `value` alone in both cases, so the decimal magnitude tells which. With M the power of ten
            // just above the first significant digit (digits before the point count up, zeros after it count
            // down, the exponent adds), the number lies in [10^(M-1), 10^M): it is >= 1 exactly when M > 0,
            // and an out-of-range number >= 1 overflowed. Exponents are clamped at 1e9 above, far beyond any
            // digit count that could change the sign of M.
            long long magnitude = exponent;
            std::size_t first_nonzero = int_start;
            while (first_nonzero < int_end && text_[first_nonzero] == '0') ++first_nonzero;
            if (first_nonzero < int_end) {
                magnitude += static_cast<long long>(int_end - first_nonzero);
            } else {
                std::size_t zeros = fraction_start;
                while (zeros < fraction_end && text_[zeros] == '0') ++zeros;
                magnitude -= static_cast<long long>(zeros - fraction_start);
            }
            if (magnitude > 0) fail(start, "number " + shorten(literal) + " is too large for a double");
            return json(negative ? -0.0 : 0.0);
        }
        if (ec != std::errc() || end != literal.data() + literal.size() || !std::isfinite(value)) {
            fail(start, "number " + shorten(literal) + " cannot be represented");
        }
        return json(value);
    }
};

JsonDocument JsonDocument::parse(std::string_view text, std::string origin) {
    JsonDocument document;
    document.origin_ = std::move(origin);
    JsonParser(text, document).run();
    return document;
}

const nlohmann::json* JsonDocument::find(std::string_view pointer) const {
    auto tokens = split_pointer(pointer);
    if (!tokens) return nullptr;
    const json* node = &root_;
    for (const std::string& token : *tokens) {
        if (node->is_object()) {
            auto it = node->find(token);
            if (it == node->end()) return nullptr;
            node = &*it;
        } else if (node->is_array()) {
            auto index = parse_index(token);
            if (!index || *index >= node->size()) return nullptr;
            node = &(*node)[*index];
        } else {
            return nullptr;
        }
    }
    return node;
}

std::optional<std::size_t> JsonDocument::place_of(std::string_view pointer, const Member** member) const {
    if (places_.empty()) return std::nullopt;
    auto tokens = split_pointer(pointer);
    if (!tokens) return std::nullopt;
    // A patched value, or one inside it, no longer stands where the text put it.
    for (const auto& [patched, label] : labels_) {
        if (is_within(pointer, patched)) return std::nullopt;
    }
    std::size_t place = 0;
    const Member* last = nullptr;
    for (const std::string& token : *tokens) {
        if (auto it = members_.find(MemberName{place, token}); it != members_.end()) {
            last = &it->second;
            place = it->second.place;
        } else if (auto index = parse_index(token); index && *index < places_[place].element_count) {
            last = nullptr;
            place = element_places_[places_[place].first_element + *index];
        } else {
            return std::nullopt;
        }
    }
    if (member) *member = last;
    return place;
}

std::optional<SourceLocation> JsonDocument::location(std::string_view pointer) const {
    auto place = place_of(pointer);
    if (!place) return std::nullopt;
    return places_[*place].value;
}

std::optional<SourceLocation> JsonDocument::key_location(std::string_view pointer) const {
    const Member* member = nullptr;
    if (!place_of(pointer, &member) || !member) return std::nullopt;
    return member->key;
}

std::string JsonDocument::where(std::string_view pointer) const {
    // Walk outwards: the nearest value that was patched or parsed decides.
    std::string current(pointer);
    while (true) {
        if (auto label = labels_.find(current); label != labels_.end()) return label->second;
        if (auto at = location(current)) return format_location(origin_, *at);
        if (current.empty()) return origin_;
        current = parent_of(current);
    }
}

std::string JsonDocument::where_key(std::string_view pointer) const {
    if (auto at = key_location(pointer)) return format_location(origin_, *at);
    return where(pointer);
}

void JsonDocument::set(std::string_view pointer, nlohmann::json value, std::string label) {
    auto tokens = split_pointer(pointer);
    if (!tokens) throw InputError(label + ": \"" + std::string(pointer) + "\" is not a valid JSON pointer");
    json* node = &root_;
    std::string resolved;  // the pointer with "-" replaced by the index it appends at
    // The outermost member this set creates: the label covers it, so a message about a key the patch
    // invented ("--set render..width=3" makes "/render/") names the patch, not the scene file.
    std::optional<std::string> created;
    for (const std::string& token : *tokens) {
        if (node->is_null()) *node = json::object();  // a missing enclosing object is created
        if (node->is_object()) {
            const bool exists = node->contains(token);
            resolved = pointer_append(resolved, token);
            if (!exists && !created) created = resolved;
            node = &(*node)[token];
        } else if (node->is_array()) {
            std::optional<std::size_t> index = token == "-" ? std::optional(node->size()) : parse_index(token);
            if (!index || *index > node->size()) {
                throw InputError(label + ": " + (resolved.empty() ? "/" : resolved) + " has no element \"" + token +
                                 "\" (array of " + std::to_string(node->size()) + ")");
            }
            const bool appends = *index == node->size();
            if (appends) node->push_back(nullptr);
            // An appended element changes its array (its length, which a message may be about): the label
            // covers the array.
            if (appends && !created) created = resolved;
            resolved = pointer_append(resolved, *index);
            node = &(*node)[*index];
        } else {
            throw InputError(label + ": " + (resolved.empty() ? "/" : resolved) + " is a " + node->type_name() +
                             ", not an object or array");
        }
    }
    *node = std::move(value);

    // What the text said about the replaced value and everything inside it is hidden by the label
    // (place_of stops at it); labels of earlier patches inside it are forgotten.
    const std::string& labelled = created ? *created : resolved;
    std::erase_if(labels_, [&](const auto& entry) { return is_within(entry.first, labelled); });
    labels_[labelled] = std::move(label);
}

void JsonDocument::remove(std::string_view pointer, std::string label) {
    auto tokens = split_pointer(pointer);
    if (!tokens) throw InputError(label + ": \"" + std::string(pointer) + "\" is not a valid JSON pointer");
    if (tokens->empty()) throw InputError(label + ": the whole scene cannot be removed");
    json* node = &root_;
    std::string resolved;
    for (std::size_t i = 0; i < tokens->size(); ++i) {
        const std::string& token = (*tokens)[i];
        const bool last = i + 1 == tokens->size();
        const std::string here = resolved.empty() ? "/" : resolved;
        if (node->is_object()) {
            if (!node->contains(token)) throw InputError(label + ": " + here + " has no key \"" + token + "\"");
            resolved = pointer_append(resolved, token);
            if (last) {
                node->erase(token);
                break;
            }
            node = &(*node)[token];
        } else if (node->is_array()) {
            const std::optional<std::size_t> index = parse_index(token);
            if (!index || *index >= node->size())
                throw InputError(label + ": " + here + " has no element \"" + token + "\" (array of " +
                                 std::to_string(node->size()) + ")");
            resolved = pointer_append(resolved, *index);
            if (last) {
                node->erase(*index);
                break;
            }
            node = &(*node)[*index];
        } else {
            throw InputError(label + ": " + here + " is a " + node->type_name() + ", not an object or array");
        }
    }
    // A message about the key now missing names the --unset (ObjectReader::required).
    std::erase_if(labels_, [&](const auto& entry) { return is_within(entry.first, resolved); });
    removed_[resolved] = std::move(label);
}

bool JsonDocument::is_patched(std::string_view pointer) const {
    return std::any_of(labels_.begin(), labels_.end(),
                       [&](const auto& entry) { return is_within(pointer, entry.first); });
}

std::optional<std::string> JsonDocument::removed_by(std::string_view pointer) const {
    const auto it = removed_.find(std::string(pointer));
    if (it == removed_.end()) return std::nullopt;
    return it->second;
}

std::string pointer_append(std::string_view parent, std::string_view key) {
    std::string out(parent);
    out.reserve(parent.size() + key.size() + 1);
    out += '/';
    for (char c : key) {
        if (c == '~') {
            out += "~0";
        } else if (c == '/') {
            out += "~1";
        } else {
            out += c;
        }
    }
    return out;
}

std::string pointer_append(std::string_view parent, std::size_t index) {
    return std::string(parent) + "/" + std::to_string(index);
}

std::string shorten(std::string_view text) {
    std::size_t characters = 0;
    for (std::size_t i = 0; i < text.size(); ++i) {
        if (is_utf8_continuation(static_cast<unsigned char>(text[i]))) continue;
        if (characters++ == kMaxShownChars) return std::string(text.substr(0, i)) + "...";
    }
    return std::string(text);
}

std::string shorten_pointer(std::string_view pointer) {
    std::string out;
    std::size_t pos = 0;
    while (pos < pointer.size()) {
        std::size_t end = std::min(pointer.find('/', pos + 1), pointer.size());
        std::string token = shorten(pointer.substr(pos, end - pos));
        // A cut must not leave half of a "~0" or "~1" escape behind.
        if (token.ends_with("~...")) token.erase(token.size() - 4, 1);
        out += token;
        pos = end;
    }
    return out;
}

}  // namespace volcast::scene
