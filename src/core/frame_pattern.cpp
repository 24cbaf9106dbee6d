#include "core/frame_pattern.h"

#include <algorithm>

#include <cstdio>

#include <charconv>
#include <limits>
#include <system_error>
#include <unordered_map>

#include "core/error.h"
#include "core/text.h"

namespace volcast {
namespace {

constexpr std::string_view kFieldHint =
    "a frame field is %d, %Nd or %0Nd with N from 1 to 9; write %% for a literal percent sign";

// In quotes; a path longer than a message can carry keeps its start and its end (where the file name
// and the frame field usually are), cut at UTF-8 character boundaries.
// Control characters as \n, \t or \xHH, so that a message about a name stays on one line.
std::string visible(std::string_view text) {
    std::string out;
    for (const char c : text) {
        const auto byte = static_cast<unsigned char>(c);
        if (byte >= 0x20 && byte != 0x7f) {
            out += c;
        } else if (c == '\n') {
            out += "\\n";
        } else if (c == '\t') {
            out += "\\t";
        } else {
            char code[8];
            std::snprintf(code, sizeof code, "\\x%02X", unsigned(byte));
            out += code;
        }
    }
    return out;
}

std::string quoted(std::string_view text) {
    // Bytes kept of each end; a path at most kSlack longer than both is quoted whole, since "...", the
    // closing quote and " (N bytes)" would take about as much.
    constexpr std::size_t kHead = 60, kTail = 40, kSlack = 16;
    if (text.size() <= kHead + kTail + kSlack) return "\"" + visible(text) + "\"";
    const std::size_t head = utf8_floor(text, kHead), tail = utf8_floor(text, text.size() - kTail);
    return "\"" + visible(text.substr(0, head)) + "..." + visible(text.substr(tail)) + "\" (" +
           std::to_string(text.size()) + " bytes)";
}

bool is_digit(char c) { return c >= '0' && c <= '9'; }

// The extent of the printf conversion spec starting at `text[at] == '%'`, read the way printf would read
// it (flags, width, precision, length, conversion), so that the message quotes the whole field the user
// wrote ("%5.2f", not "%5"). Returns the length; `complete` is false when the path ends inside the spec.
std::size_t spec_length(std::string_view text, std::size_t at, bool& complete) {
    std::size_t i = at + 1;
    const auto skip = [&](std::string_view set) {
        while (i < text.size() && set.find(text[i]) != std::string_view::npos) ++i;
    };
    skip("-+ #0'");
    skip("0123456789*");
    if (i < text.size() && text[i] == '.') {
        ++i;
        skip("0123456789*");
    }
    skip("hlLqjzt");
    complete = i < text.size();
    if (complete) {
        ++i;  // the conversion character, with its UTF-8 continuation bytes so the quote stays valid
        while (i < text.size() && (static_cast<unsigned char>(text[i]) & 0xC0) == 0x80) ++i;
    }
    return i - at;
}

// The decimal digits of |value|, valid for every int64 including the minimum.
std::string magnitude_digits(std::int64_t value) {
    std::uint64_t magnitude = static_cast<std::uint64_t>(value);
    if (value < 0) magnitude = ~magnitude + 1;  // two's complement negation, defined for INT64_MIN
    char buffer[std::numeric_limits<std::uint64_t>::digits10 + 1];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, magnitude);
    return std::string(buffer, result.ptr);
}

std::string describe(const FrameRange& range) {
    std::string text = std::to_string(range.first);
    if (range.last != range.first) text += "-" + std::to_string(range.last);
    if (range.step != 1) text += ":" + std::to_string(range.step);
    return text;
}

// A frame number: plain decimal digits, nothing else. nullopt when it is not one; `too_large` when it is
// but does not fit.
std::optional<std::int64_t> parse_number(std::string_view text, bool& too_large) {
    too_large = false;
    if (text.empty()) return std::nullopt;
    for (char c : text) {
        if (!is_digit(c)) return std::nullopt;
    }
    std::int64_t value = 0;
    const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
    if (result.ec == std::errc::result_out_of_range) {
        too_large = true;
        return std::nullopt;
    }
    return value;
}

// The value as typed and what is wrong with it; the CLI names its own option (--frames, --shard).
[[noreturn]] void option_error(UsageError::Subject subject, std::string_view text, std::string_view what) {
    throw UsageError(subject, std::string(text), std::string(what));
}

}  // namespace

FramePattern FramePattern::parse(std::string_view path) {
    const auto fail = [&](const std::string& what) -> void {
        throw InputError("output path " + quoted(path) + ": " + what);
    };
    if (path.empty()) fail("the path is empty");

    FramePattern pattern;
    pattern.text_ = std::string(path);
    std::string_view first_field;
    std::string* literal = &pattern.prefix_;  // where unescaped text goes: before or after the field

    for (std::size_t i = 0; i < path.size(); ++i) {
        const char c = path[i];
        // volcast prints each image's name on a line of its own for scripts: a newline (or any control
        // character) in a name would split or garble that line.
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
            char code[16];
            std::snprintf(code, sizeof code, "U+%04X", unsigned(static_cast<unsigned char>(c)));
            fail(std::string("a control character (") + code + ") at byte " + std::to_string(i) +
                 "; image names are printed one per line, so they may not hold one");
        }
        if (c != '%') {
            *literal += c;
            continue;
        }
        const std::string_view rest = path.substr(i + 1);
        if (!rest.empty() && rest[0] == '%') {
            *literal += '%';
            ++i;
            continue;
        }

        bool complete = false;
        const std::size_t length = spec_length(path, i, complete);
        const std::string_view field = path.substr(i, length);
        if (!complete) {
            fail("the field " + quoted(field) + " is cut off by the end of the path (" + std::string(kFieldHint) + ")");
        }

        int width = 0;
        bool zero_padded = false;
        if (field == "%d") {
            width = 0;
        } else if (field.size() == 3 && field[1] >= '1' && field[1] <= '9' && field[2] == 'd') {
            width = field[1] - '0';
        } else if (field.size() == 4 && field[1] == '0' && field[2] >= '1' && field[2] <= '9' && field[3] == 'd') {
            width = field[2] - '0';
            zero_padded = true;
        } else {
            fail("unsupported field " + quoted(field) + " (" + std::string(kFieldHint) + ")");
        }

        if (pattern.has_field_) {
            fail("a second frame field " + quoted(field) + " after " + quoted(first_field) +
                 " (a path may hold one frame field)");
        }
        pattern.has_field_ = true;
        pattern.width_ = width;
        pattern.zero_padded_ = zero_padded;
        first_field = field;
        literal = &pattern.suffix_;
        i += length - 1;
    }
    return pattern;
}

std::string FramePattern::name(std::int64_t frame) const {
    if (!has_field_) return prefix_;
    const std::string digits = magnitude_digits(frame);
    const bool negative = frame < 0;
    const std::size_t body = digits.size() + (negative ? 1 : 0);
    const std::size_t padding = body < static_cast<std::size_t>(width_) ? width_ - body : 0;

    std::string out = prefix_;
    if (zero_padded_) {
        if (negative) out += '-';
        out.append(padding, '0');
    } else {
        out.append(padding, ' ');
        if (negative) out += '-';
    }
    out += digits;
    out += suffix_;
    return out;
}

std::optional<std::int64_t> FramePattern::frame_of(std::string_view file) const {
    if (!has_field_ || file.size() <= prefix_.size() + suffix_.size() || !file.starts_with(prefix_) ||
        !file.ends_with(suffix_))
        return std::nullopt;
    std::string_view field = file.substr(prefix_.size(), file.size() - prefix_.size() - suffix_.size());
    while (!field.empty() && field.front() == ' ') field.remove_prefix(1);
    const bool negative = !field.empty() && field.front() == '-';
    if (negative) field.remove_prefix(1);
    if (field.empty() || field.size() > 18 || field.find_first_not_of("0123456789") != std::string_view::npos)
        return std::nullopt;
    std::int64_t magnitude = 0;
    for (const char c : field) magnitude = magnitude * 10 + (c - '0');
    const std::int64_t frame = negative ? -magnitude : magnitude;
    // Only the name this pattern gives that frame (its padding exactly), not any spelling of the number.
    if (name(frame) != file) return std::nullopt;
    return frame;
}

FrameRange parse_frame_range(std::string_view text) {
    constexpr auto option = UsageError::Subject::frame_range;
    const auto expected = [&]() {
        option_error(option, text,
                     "expected a frame A, a range A-B or A-B:STEP, or a list of them (0,5,10-20:2; frame numbers are "
                     "whole numbers from 0)");
    };
    FrameRange range;
    bool too_large = false;
    if (const std::size_t colon = text.find(':'); colon != std::string_view::npos) {
        const std::optional<std::int64_t> step = parse_number(text.substr(colon + 1), too_large);
        if (too_large) option_error(option, text, "the step is too large");
        if (!step || *step < 1 || text.find('-') > colon) expected();
        range.step = *step;
        text = text.substr(0, colon);
    }
    const std::size_t dash = text.find('-');
    const std::string_view first_text = text.substr(0, dash);
    const std::string_view last_text = dash == std::string_view::npos ? first_text : text.substr(dash + 1);

    for (auto [part, value] : {std::pair{first_text, &range.first}, std::pair{last_text, &range.last}}) {
        const std::optional<std::int64_t> number = parse_number(part, too_large);
        if (too_large) option_error(option, text, std::string(part) + " is too large a frame number");
        if (!number) expected();
        *value = *number;
    }
    if (range.first > range.last) option_error(option, text, "the first frame is after the last");
    return range;
}

std::vector<FrameRange> parse_frame_list(std::string_view text) {
    std::vector<FrameRange> ranges;
    for (;;) {
        const std::size_t comma = text.find(',');
        ranges.push_back(parse_frame_range(text.substr(0, comma)));
        if (comma == std::string_view::npos) break;
        text.remove_prefix(comma + 1);
    }
    return ranges;
}

FrameShard parse_frame_shard(std::string_view text) {
    constexpr auto option = UsageError::Subject::shard;
    const std::size_t slash = text.find('/');
    if (slash == std::string_view::npos) {
        option_error(option, text, "expected K/N, shard K of N counted from 0 (for example 0/4)");
    }
    FrameShard shard;
    bool too_large = false;
    for (auto [part, value] :
         {std::pair{text.substr(0, slash), &shard.index}, std::pair{text.substr(slash + 1), &shard.count}}) {
        const std::optional<std::int64_t> number = parse_number(part, too_large);
        if (too_large) option_error(option, text, std::string(part) + " is too large");
        if (!number) {
            option_error(option, text, "expected K/N, shard K of N counted from 0 (for example 0/4)");
        }
        *value = *number;
    }
    if (shard.count < 1) option_error(option, text, "the shard count must be at least 1");
    if (shard.index >= shard.count) {
        option_error(option, text,
                     "the shard index must be below the shard count (0 to " + std::to_string(shard.count - 1) + ")");
    }
    return shard;
}

std::vector<std::int64_t> select_frames(std::int64_t frame_count, const FrameSelection& selection) {
    if (frame_count < 0) {
        throw InputError("the sequence has a negative frame count (" + std::to_string(frame_count) + ")");
    }
    std::vector<FrameRange> ranges = selection.ranges;
    for (const FrameRange& range : ranges) {
        if (range.first < 0 || range.first > range.last || range.last >= frame_count || range.step < 1) {
            const std::string sequence = frame_count == 0 ? "which has no frames"
                                                          : "which has " + std::to_string(frame_count) + " frame" +
                                                                (frame_count == 1 ? "" : "s") + " (" +
                                                                describe(FrameRange{0, frame_count - 1}) + ")";
            throw UsageError(UsageError::Subject::frame_range, describe(range), "outside the sequence, " + sequence);
        }
    }
    if (frame_count == 0) return {};
    if (ranges.empty()) ranges.push_back({0, frame_count - 1});
    if (selection.shard) {
        const FrameShard& shard = *selection.shard;
        if (shard.count < 1 || shard.index < 0 || shard.index >= shard.count) {
            throw UsageError(UsageError::Subject::shard,
                             std::to_string(shard.index) + "/" + std::to_string(shard.count),
                             "not a shard (needs N >= 1 and 0 <= K < N)");
        }
    }
    std::vector<std::int64_t> frames;
    for (const FrameRange& range : ranges) {
        const std::int64_t step = range.step;
        // A shard keeps the frames f with f mod count == index; without one, every step is kept.
        for (std::int64_t frame = range.first;; frame += step) {
            if (!selection.shard || frame % selection.shard->count == selection.shard->index) frames.push_back(frame);
            if (range.last - frame < step) break;  // checked before adding, so frame never overflows
        }
    }
    // In increasing order; a frame two parts name stays twice, for check_unique_frame_names to report.
    std::sort(frames.begin(), frames.end());
    return frames;
}

void check_unique_frame_names(const FramePattern& pattern, std::span<const std::int64_t> frames) {
    std::unordered_map<std::string, std::int64_t> owner;
    owner.reserve(pattern.has_field() ? frames.size() : 1);
    for (const std::int64_t frame : frames) {
        std::string name = pattern.name(frame);
        const auto [it, inserted] = owner.try_emplace(name, frame);
        if (inserted) continue;
        const std::string both = it->second == frame
                                     ? "frame " + std::to_string(frame) + " is selected twice"
                                     : "frames " + std::to_string(it->second) + " and " + std::to_string(frame) +
                                           " would both be written to " + quoted(name);
        if (!pattern.has_field()) {
            throw InputError("output path " + quoted(pattern.text()) + " has no frame field but " +
                             std::to_string(frames.size()) + " frames are selected: " + both +
                             " (add a frame field such as %04d to the file name)");
        }
        throw InputError("output path " + quoted(pattern.text()) + ": " + both +
                         (it->second == frame ? " (" + quoted(name) + ")" : ""));
    }
}

}  // namespace volcast
