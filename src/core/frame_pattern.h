#pragma once
// Frame-name patterns ("out/frame_%04d.exr") and the choice of frames a run renders (--frames, --shard).
// Pure: no file system, no printf. A pattern is parsed once, checked strictly, and formatted by hand, so a
// user-supplied path can never reach a printf-family function.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace volcast {

// An output path with at most one printf-style frame field: %d, %Nd (space padded) or %0Nd (zero padded),
// N from 1 to 9. "%%" is a literal percent sign, anywhere in the path (directories included). Everything
// else that starts with '%' is an InputError naming the path and the field.
class FramePattern {
public:
    static FramePattern parse(std::string_view path);
    FramePattern() = default;  // the empty path, until assigned a parsed one

    bool has_field() const { return has_field_; }

    // The file name of `frame`. Numbers wider than the field are written in full, never truncated.
    // Negative numbers are formatted as printf would: the sign counts towards the width and comes
    // before the zeros ("%04d" of -5 is "-005", "%4d" is "  -5"), so distinct frames keep distinct
    // names. Without a field every frame gets the same name: see check_unique_frame_names.
    std::string name(std::int64_t frame) const;

    // The frame whose name this is, if the pattern gives it to one (its padding exactly): how a sequence on
    // disk is found again (volcast compare).
    std::optional<std::int64_t> frame_of(std::string_view file) const;

    // The pattern exactly as given ("%%" still escaped).
    std::string text() const { return text_; }

private:
    std::string text_;
    std::string prefix_;  // before the field, "%%" already unescaped; the whole name without a field
    std::string suffix_;  // after the field, unescaped
    int width_ = 0;       // 0 for plain %d
    bool zero_padded_ = false;
    bool has_field_ = false;
};

// Frames first, first + step, .. up to last, both ends included (--frames A-B, A-B:S, or A for one).
struct FrameRange {
    std::int64_t first = 0;
    std::int64_t last = 0;
    std::int64_t step = 1;
};

// Shard `index` of `count`: the frames f with f mod count == index (--shard K/N). The frame number is
// the sequence's, not the position within a range, so shards of different ranges line up.
struct FrameShard {
    std::int64_t index = 0;
    std::int64_t count = 1;
};

struct FrameSelection {
    std::vector<FrameRange> ranges;   // empty: the whole sequence
    std::optional<FrameShard> shard;  // none: every selected frame
};

// One part of --frames: "A-B" (0 <= A <= B), "A-B:S" (S >= 1) or "A". Plain decimal digits only, no
// signs or spaces.
FrameRange parse_frame_range(std::string_view text);
// The value of --frames: parts separated by commas, e.g. "0,5,10-20:2".
std::vector<FrameRange> parse_frame_list(std::string_view text);

// The value of --shard: "K/N" with N >= 1 and 0 <= K < N.
FrameShard parse_frame_shard(std::string_view text);

// The frames to render, in increasing order, of a sequence with frames 0..frame_count-1. A range must lie
// inside the sequence (an InputError naming both otherwise). A shard may select no frames at all (for
// example --frames 4 --shard 1/2): that is an empty list, not an error, so that N workers can always be
// started over any range.
std::vector<std::int64_t> select_frames(std::int64_t frame_count, const FrameSelection& selection);

// Throws an InputError when two of `frames` would be written to the same file: a pattern without a field
// and more than one frame, or a frame listed twice. The message names both frames and the file.
void check_unique_frame_names(const FramePattern& pattern, std::span<const std::int64_t> frames);

}  // namespace volcast
