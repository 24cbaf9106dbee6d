// Frame-name patterns and frame selection: formatting checked against printf as an oracle, every rejected
// field, --frames / --shard parsing, the shard partition property, and file-name collisions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <functional>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "cli/errors.h"
#include "core/error.h"
#include "core/frame_pattern.h"

namespace volcast {
namespace {

using Frames = std::vector<std::int64_t>;

// The message of the InputError `action` throws, or "" when it throws nothing. A UsageError is shown as
// the CLI shows it (cli/errors.h), after the option its subject is: core knows no flags.
std::string error_of(const std::function<void()>& action) {
    try {
        action();
    } catch (const UsageError& error) {
        return cli::judge(error).message;
    } catch (const InputError& error) {
        return error.what();
    }
    return "";
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// What printf writes for a field of `width` (0: plain %d), used as the reference for our formatting.
std::string printf_field(int width, bool zero_padded, std::int64_t value) {
    char buffer[64];
    const long long v = value;
    if (width == 0) {
        std::snprintf(buffer, sizeof buffer, "%lld", v);
    } else if (zero_padded) {
        std::snprintf(buffer, sizeof buffer, "%0*lld", width, v);
    } else {
        std::snprintf(buffer, sizeof buffer, "%*lld", width, v);
    }
    return buffer;
}

// ---- formatting ------------------------------------------------------------------------------------

TEST(FramePattern, FormatsPlainSpaceAndZeroPaddedFields) {
    EXPECT_EQ(FramePattern::parse("out/frame_%d.exr").name(7), "out/frame_7.exr");
    EXPECT_EQ(FramePattern::parse("out/frame_%4d.exr").name(7), "out/frame_   7.exr");
    EXPECT_EQ(FramePattern::parse("out/frame_%04d.exr").name(7), "out/frame_0007.exr");
    EXPECT_EQ(FramePattern::parse("out/frame_%04d.exr").name(0), "out/frame_0000.exr");
    EXPECT_EQ(FramePattern::parse("%1d").name(3), "3");
    EXPECT_EQ(FramePattern::parse("f%09d").name(12), "f000000012");
}

TEST(FramePattern, WiderNumbersAreNeverTruncated) {
    EXPECT_EQ(FramePattern::parse("f_%02d.png").name(105), "f_105.png");
    EXPECT_EQ(FramePattern::parse("f_%2d.png").name(12345), "f_12345.png");
    EXPECT_EQ(FramePattern::parse("f_%04d.png").name(1234), "f_1234.png");
    EXPECT_EQ(FramePattern::parse("%03d").name(std::numeric_limits<std::int64_t>::max()), "9223372036854775807");
}

// Our choice for negative frames (documented in the header): formatted as printf would.
TEST(FramePattern, NegativeFramesAreFormattedLikePrintf) {
    EXPECT_EQ(FramePattern::parse("f%04d").name(-5), "f-005");
    EXPECT_EQ(FramePattern::parse("f%4d").name(-5), "f  -5");
    EXPECT_EQ(FramePattern::parse("f%d").name(-5), "f-5");
    EXPECT_EQ(FramePattern::parse("%02d").name(-123), "-123");
    EXPECT_EQ(FramePattern::parse("%d").name(std::numeric_limits<std::int64_t>::min()), "-9223372036854775808");
}

TEST(FramePattern, AgreesWithPrintfOnEveryFieldShape) {
    const std::int64_t values[] = {0,
                                   1,
                                   -1,
                                   9,
                                   10,
                                   99,
                                   100,
                                   12345,
                                   123456789,
                                   1234567890,
                                   -42,
                                   -123456789,
                                   std::numeric_limits<std::int64_t>::max(),
                                   std::numeric_limits<std::int64_t>::min()};
    for (int width = 0; width <= 9; ++width) {
        for (bool zero_padded : {false, true}) {
            if (width == 0 && zero_padded) continue;
            std::string field = "%";
            if (zero_padded) field += '0';
            if (width > 0) field += std::to_string(width);
            field += 'd';
            const FramePattern pattern = FramePattern::parse("a/" + field + ".exr");
            for (std::int64_t value : values) {
                SCOPED_TRACE(field + " of " + std::to_string(value));
                EXPECT_EQ(pattern.name(value), "a/" + printf_field(width, zero_padded, value) + ".exr");
            }
        }
    }
}

TEST(FramePattern, DoublePercentIsALiteralPercentSign) {
    const FramePattern with_field = FramePattern::parse("100%%/f_%03d_%%.exr");
    EXPECT_TRUE(with_field.has_field());
    EXPECT_EQ(with_field.name(4), "100%/f_004_%.exr");
    EXPECT_EQ(with_field.text(), "100%%/f_%03d_%%.exr");

    // "%%d" is the text "%d", not a field; "%%%d" is a percent sign and then a field.
    const FramePattern escaped = FramePattern::parse("f%%d.exr");
    EXPECT_FALSE(escaped.has_field());
    EXPECT_EQ(escaped.name(3), "f%d.exr");
    EXPECT_EQ(FramePattern::parse("f%%%d.exr").name(3), "f%3.exr");
    EXPECT_EQ(FramePattern::parse("%%").name(0), "%");
}

TEST(FramePattern, APathWithoutAFieldNamesOneFile) {
    const FramePattern pattern = FramePattern::parse("out/still.exr");
    EXPECT_FALSE(pattern.has_field());
    EXPECT_EQ(pattern.name(0), "out/still.exr");
    EXPECT_EQ(pattern.name(17), "out/still.exr");
    EXPECT_EQ(pattern.text(), "out/still.exr");
}

TEST(FramePattern, TheFieldMayBeInADirectory) {
    EXPECT_EQ(FramePattern::parse("shot_%03d/beauty.exr").name(2), "shot_002/beauty.exr");
}

// ---- rejected patterns -----------------------------------------------------------------------------

TEST(FramePattern, RejectsEveryOtherField) {
    const struct {
        const char* path;
        const char* field;  // what the message must quote
    } cases[] = {
        {"out/%s.exr", "\"%s\""},       {"out/%n.exr", "\"%n\""},     {"out/%x.exr", "\"%x\""},
        {"out/%5.2f.exr", "\"%5.2f\""}, {"out/%-4d.exr", "\"%-4d\""}, {"out/%+d.exr", "\"%+d\""},
        {"out/% d.exr", "\"% d\""},     {"out/%*d.exr", "\"%*d\""},   {"out/%ld.exr", "\"%ld\""},
        {"out/%lld.exr", "\"%lld\""},   {"out/%i.exr", "\"%i\""},     {"out/%u.exr", "\"%u\""},
        {"out/%0d.exr", "\"%0d\""},     {"out/%00d.exr", "\"%00d\""}, {"out/%10d.exr", "\"%10d\""},
        {"out/%010d.exr", "\"%010d\""}, {"out/%#d.exr", "\"%#d\""},   {"out/%.3d.exr", "\"%.3d\""},
        {"out/%5%.exr", "\"%5%\""},     {"out/%p.exr", "\"%p\""},     {"out/%a.exr", "\"%a\""},
    };
    for (const auto& c : cases) {
        SCOPED_TRACE(c.path);
        const std::string message = error_of([&] { FramePattern::parse(c.path); });
        EXPECT_TRUE(contains(message, std::string("\"") + c.path + "\"")) << message;
        EXPECT_TRUE(contains(message, std::string("unsupported field ") + c.field)) << message;
    }
}

TEST(FramePattern, RejectsAFieldCutOffByTheEnd) {
    for (const char* path : {"out/frame%", "out/frame_%04", "out/%%%", "out/%l"}) {
        SCOPED_TRACE(path);
        const std::string message = error_of([&] { FramePattern::parse(path); });
        EXPECT_TRUE(contains(message, std::string("\"") + path + "\"")) << message;
        EXPECT_TRUE(contains(message, "cut off by the end of the path")) << message;
    }
    EXPECT_TRUE(contains(error_of([] { FramePattern::parse("out/frame%"); }), "field \"%\" is cut off"));
}

TEST(FramePattern, RejectsTwoFrameFields) {
    const std::string message = error_of([] { FramePattern::parse("out/%d/f_%04d.exr"); });
    EXPECT_TRUE(contains(message, "\"out/%d/f_%04d.exr\"")) << message;
    EXPECT_TRUE(contains(message, "second frame field \"%04d\" after \"%d\"")) << message;
    EXPECT_FALSE(error_of([] { FramePattern::parse("%d%d"); }).empty());
}

TEST(FramePattern, RejectsAnEmptyPath) {
    EXPECT_TRUE(contains(error_of([] { FramePattern::parse(""); }), "empty"));
}

TEST(FramePattern, TheMessageQuotesAWholeMultibyteConversion) {
    // "%é" must be quoted with both bytes of the é, so the message stays valid UTF-8.
    const std::string message = error_of([] { FramePattern::parse("out/%\xC3\xA9.exr"); });
    EXPECT_TRUE(contains(message, "unsupported field \"%\xC3\xA9\"")) << message;
}

// ---- --frames and --shard --------------------------------------------------------------------------

TEST(FrameRange, ParsesARangeOrOneFrame) {
    const FrameRange range = parse_frame_range("3-17");
    EXPECT_EQ(range.first, 3);
    EXPECT_EQ(range.last, 17);
    const FrameRange one = parse_frame_range("42");
    EXPECT_EQ(one.first, 42);
    EXPECT_EQ(one.last, 42);
    const FrameRange same = parse_frame_range("0-0");
    EXPECT_EQ(same.first, 0);
    EXPECT_EQ(same.last, 0);
    EXPECT_EQ(parse_frame_range("007-010").last, 10);
}

TEST(FrameRange, RejectsAReversedRange) {
    EXPECT_EQ(error_of([] { parse_frame_range("5-2"); }), "--frames 5-2: the first frame is after the last");
}

TEST(FrameRange, RejectsMalformedText) {
    for (const char* text :
         {"", "-", "-5", "5-", "1-2-3", "a", "1-x", " 1", "1 ", "+1", "1..4", "3--1", "1,2", "0x10", "1.5"}) {
        SCOPED_TRACE(text);
        const std::string message = error_of([&] { parse_frame_range(text); });
        EXPECT_EQ(message.rfind(std::string("--frames ") + text + ": ", 0), 0u) << message;
        EXPECT_TRUE(contains(message, "expected a frame A, a range A-B or A-B:STEP")) << message;
    }
    for (const char* text : {"1-5:0", "1-5:", "1:2-5", "1-5:x", "1-5:-1"})
        EXPECT_TRUE(contains(error_of([&] { parse_frame_range(text); }), "expected a frame A")) << text;
}

TEST(FrameRange, ListsAndStepsSelectWhatTheySay) {
    EXPECT_EQ(select_frames(30, {parse_frame_list("0,5,10-20:2"), {}}), (Frames{0, 5, 10, 12, 14, 16, 18, 20}));
    EXPECT_EQ(select_frames(30, {parse_frame_list("21-29:4,3"), {}}), (Frames{3, 21, 25, 29}));
    EXPECT_EQ(select_frames(30, {parse_frame_list("0-29:5"), FrameShard{0, 2}}), (Frames{0, 10, 20}));
    EXPECT_EQ(error_of([] {
                  select_frames(10, {parse_frame_list("0,4-12:2"), {}});
              }),
              "--frames 4-12:2: outside the sequence, which has 10 frames (0-9)");
    EXPECT_TRUE(contains(error_of([] { parse_frame_list("1,,2"); }), "--frames : expected")) << "an empty part";
    // A frame named twice is reported by the name check, not rendered twice.
    const Frames twice = select_frames(10, {parse_frame_list("2,1-3"), {}});
    EXPECT_EQ(twice, (Frames{1, 2, 2, 3}));
    EXPECT_TRUE(contains(error_of([&] { check_unique_frame_names(FramePattern::parse("f_%04d.exr"), twice); }),
                         "selected twice"));
}

TEST(FrameRange, RejectsNumbersTooLarge) {
    const std::string message = error_of([] { parse_frame_range("0-99999999999999999999"); });
    EXPECT_EQ(message, "--frames 0-99999999999999999999: 99999999999999999999 is too large a frame number");
}

TEST(FrameShard, ParsesIndexAndCount) {
    const FrameShard shard = parse_frame_shard("2/5");
    EXPECT_EQ(shard.index, 2);
    EXPECT_EQ(shard.count, 5);
    const FrameShard only = parse_frame_shard("0/1");
    EXPECT_EQ(only.index, 0);
    EXPECT_EQ(only.count, 1);
}

TEST(FrameShard, RejectsBadShards) {
    EXPECT_EQ(error_of([] { parse_frame_shard("0/0"); }), "--shard 0/0: the shard count must be at least 1");
    EXPECT_EQ(error_of([] { parse_frame_shard("4/4"); }),
              "--shard 4/4: the shard index must be below the shard count (0 to 3)");
    EXPECT_EQ(error_of([] { parse_frame_shard("9/2"); }),
              "--shard 9/2: the shard index must be below the shard count (0 to 1)");
    for (const char* text : {"", "3", "/", "1/", "/4", "-1/4", "1/-4", "1/4/2", "a/b", "1 /4", "+1/4"}) {
        SCOPED_TRACE(text);
        const std::string message = error_of([&] { parse_frame_shard(text); });
        EXPECT_EQ(message.rfind(std::string("--shard ") + text + ": expected K/N", 0), 0u) << message;
    }
    EXPECT_TRUE(contains(error_of([] { parse_frame_shard("0/99999999999999999999"); }), "too large"));
}

// ---- selection -------------------------------------------------------------------------------------

TEST(SelectFrames, TheWholeSequenceByDefault) {
    EXPECT_EQ(select_frames(5, {}), (Frames{0, 1, 2, 3, 4}));
    EXPECT_EQ(select_frames(1, {}), (Frames{0}));
    EXPECT_TRUE(select_frames(0, {}).empty());
}

TEST(SelectFrames, ARangeIsInclusive) {
    EXPECT_EQ(select_frames(10, {{FrameRange{3, 6}}, {}}), (Frames{3, 4, 5, 6}));
    EXPECT_EQ(select_frames(10, {{FrameRange{9, 9}}, {}}), (Frames{9}));
    EXPECT_EQ(select_frames(10, {{FrameRange{0, 9}}, {}}), select_frames(10, {}));
}

TEST(SelectFrames, ARangeOutsideTheSequenceNamesBoth) {
    EXPECT_EQ(error_of([] {
                  select_frames(50, {{FrameRange{40, 60}}, {}});
              }),
              "--frames 40-60: outside the sequence, which has 50 frames (0-49)");
    EXPECT_EQ(error_of([] {
                  select_frames(50, {{FrameRange{50, 50}}, {}});
              }),
              "--frames 50: outside the sequence, which has 50 frames (0-49)");
    EXPECT_EQ(error_of([] {
                  select_frames(1, {{FrameRange{1, 2}}, {}});
              }),
              "--frames 1-2: outside the sequence, which has 1 frame (0)");
    EXPECT_EQ(error_of([] {
                  select_frames(0, {{FrameRange{0, 3}}, {}});
              }),
              "--frames 0-3: outside the sequence, which has no frames");
    EXPECT_FALSE(error_of([] { select_frames(-1, {}); }).empty());
}

TEST(SelectFrames, AShardTakesEveryNthFrame) {
    EXPECT_EQ(select_frames(10, {{}, FrameShard{1, 3}}), (Frames{1, 4, 7}));
    EXPECT_EQ(select_frames(10, {{}, FrameShard{0, 3}}), (Frames{0, 3, 6, 9}));
    EXPECT_EQ(select_frames(10, {{}, FrameShard{0, 1}}), select_frames(10, {}));
    EXPECT_EQ(select_frames(3, {{}, FrameShard{5, 8}}), Frames{});
}

TEST(SelectFrames, ShardsPartitionTheSequence) {
    constexpr std::int64_t kFrames = 50;
    for (std::int64_t count = 1; count <= 7; ++count) {
        SCOPED_TRACE("N = " + std::to_string(count));
        std::vector<int> seen(kFrames, 0);
        for (std::int64_t index = 0; index < count; ++index) {
            const Frames frames = select_frames(kFrames, {{}, FrameShard{index, count}});
            EXPECT_TRUE(std::is_sorted(frames.begin(), frames.end()));
            EXPECT_TRUE(std::adjacent_find(frames.begin(), frames.end()) == frames.end());
            for (std::int64_t frame : frames) {
                ASSERT_GE(frame, 0);
                ASSERT_LT(frame, kFrames);
                EXPECT_EQ(frame % count, index);
                ++seen[static_cast<std::size_t>(frame)];
            }
        }
        for (std::int64_t frame = 0; frame < kFrames; ++frame) {
            EXPECT_EQ(seen[static_cast<std::size_t>(frame)], 1) << "frame " << frame;
        }
    }
}

TEST(SelectFrames, ARangeAndAShardCombine) {
    // The shard keeps the sequence's numbering: frames f of 10..20 with f mod 3 == 0.
    EXPECT_EQ(select_frames(30, {{FrameRange{10, 20}}, FrameShard{0, 3}}), (Frames{12, 15, 18}));
    EXPECT_EQ(select_frames(30, {{FrameRange{10, 20}}, FrameShard{1, 3}}), (Frames{10, 13, 16, 19}));
    EXPECT_EQ(select_frames(30, {{FrameRange{10, 20}}, FrameShard{2, 3}}), (Frames{11, 14, 17, 20}));
    // A shard may select nothing from a short range.
    EXPECT_EQ(select_frames(30, {{FrameRange{4, 4}}, FrameShard{1, 2}}), Frames{});
    EXPECT_EQ(select_frames(30, {{FrameRange{4, 4}}, FrameShard{0, 2}}), (Frames{4}));
    // The range is still checked when a shard is given.
    EXPECT_FALSE(error_of([] { select_frames(30, {{FrameRange{25, 35}}, FrameShard{0, 2}}); }).empty());

    // Every range of a short sequence, split every way: the shards partition the range, in order.
    for (std::int64_t first = 0; first < 12; ++first) {
        for (std::int64_t last = first; last < 12; ++last) {
            for (std::int64_t count = 1; count <= 5; ++count) {
                Frames merged;
                for (std::int64_t index = 0; index < count; ++index) {
                    const Frames part = select_frames(12, {{FrameRange{first, last}}, FrameShard{index, count}});
                    EXPECT_TRUE(std::is_sorted(part.begin(), part.end()));
                    merged.insert(merged.end(), part.begin(), part.end());
                }
                std::sort(merged.begin(), merged.end());
                EXPECT_EQ(merged, select_frames(12, {{FrameRange{first, last}}, {}}))
                    << first << "-" << last << " in " << count << " shards";
            }
        }
    }
}

TEST(SelectFrames, ARangeAtTheTopOfInt64DoesNotOverflow) {
    constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
    const FrameRange top{kMax - 3, kMax - 1};  // frames ...804, ...805, ...806
    EXPECT_EQ(select_frames(kMax, {{top}, {}}), (Frames{kMax - 3, kMax - 2, kMax - 1}));
    EXPECT_EQ(select_frames(kMax, {{top}, FrameShard{804, 1000}}), (Frames{kMax - 3}));
    EXPECT_EQ(select_frames(kMax, {{top}, FrameShard{806, 1000}}), (Frames{kMax - 1}));
    EXPECT_EQ(select_frames(kMax, {{top}, FrameShard{0, 1000}}), Frames{});
    EXPECT_EQ(select_frames(kMax, {{top}, FrameShard{kMax - 1, kMax}}), (Frames{kMax - 1}));
    EXPECT_EQ(select_frames(kMax, {{top}, FrameShard{1, kMax}}), Frames{});
    EXPECT_EQ(select_frames(kMax, {{top}, FrameShard{kMax - 2, kMax - 1}}), (Frames{kMax - 2}));
}

// ---- collisions ------------------------------------------------------------------------------------

TEST(FrameNames, DistinctFramesWithAFieldNeverCollide) {
    const Frames frames = {5, 105, 1005, 0, 99, 100};
    EXPECT_EQ(error_of([&] { check_unique_frame_names(FramePattern::parse("f_%02d.exr"), frames); }), "");
    EXPECT_EQ(error_of([&] { check_unique_frame_names(FramePattern::parse("f_%3d.exr"), frames); }), "");
    EXPECT_EQ(error_of([&] { check_unique_frame_names(FramePattern::parse("f_%d.exr"), frames); }), "");
}

TEST(FrameNames, APathWithoutAFieldTakesOneFrame) {
    const FramePattern still = FramePattern::parse("out/still.exr");
    EXPECT_EQ(error_of([&] { check_unique_frame_names(still, Frames{7}); }), "");
    EXPECT_EQ(error_of([&] { check_unique_frame_names(still, Frames{}); }), "");
    const std::string message = error_of([&] { check_unique_frame_names(still, Frames{3, 4, 5}); });
    EXPECT_TRUE(contains(message, "\"out/still.exr\" has no frame field but 3 frames are selected")) << message;
    EXPECT_TRUE(contains(message, "frames 3 and 4 would both be written to \"out/still.exr\"")) << message;
}

TEST(FrameNames, AFrameListedTwiceIsReported) {
    const std::string message = error_of([] {
        check_unique_frame_names(FramePattern::parse("f_%04d.exr"), Frames{1, 2, 1});
    });
    EXPECT_TRUE(contains(message, "frame 1 is selected twice")) << message;
    EXPECT_TRUE(contains(message, "\"f_0001.exr\"")) << message;
}

TEST(FrameNames, SelectedFramesOfAFieldPatternAreUnique) {
    const FramePattern pattern = FramePattern::parse("f_%02d.exr");
    const Frames frames = select_frames(300, {{FrameRange{0, 299}}, FrameShard{1, 2}});
    EXPECT_EQ(error_of([&] { check_unique_frame_names(pattern, frames); }), "");
    std::set<std::string> names;
    for (std::int64_t frame : frames) names.insert(pattern.name(frame));
    EXPECT_EQ(names.size(), frames.size());
}

TEST(FramePattern, AVeryLongPathIsQuotedByItsStartAndEnd) {
    // 3000 two-byte characters, then a bad field: the message keeps both ends, whole characters only.
    std::string path = "out/";
    for (int i = 0; i < 3000; ++i) path += "\xC3\xA9";
    path += "/frame_%s.exr";
    const std::string message = error_of([&] { FramePattern::parse(path); });
    EXPECT_LT(message.size(), 400u) << message.size();
    EXPECT_TRUE(contains(message, "/frame_%s.exr\" (" + std::to_string(path.size()) + " bytes)")) << message;
    EXPECT_TRUE(contains(message, "\"out/\xC3\xA9")) << message;
    EXPECT_TRUE(contains(message, "unsupported field \"%s\"")) << message;
    for (std::size_t i = 0; i + 1 < message.size(); ++i)  // never half of a two-byte character
        if (static_cast<unsigned char>(message[i]) == 0xC3) {
            EXPECT_EQ(static_cast<unsigned char>(message[i + 1]), 0xA9);
        }
}

}  // namespace
}  // namespace volcast
