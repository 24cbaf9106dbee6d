// The output-name pattern, --frames and --shard parsers.
#include "core/frame_pattern.h"
#include "fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text = volcast::fuzz::text_of(data, size);
    volcast::fuzz::expect_only_input_errors([&] {
        const volcast::FramePattern pattern = volcast::FramePattern::parse(text);
        for (std::int64_t frame : {std::int64_t(0), std::int64_t(7), std::int64_t(123456789)})
            volcast::fuzz::require(!pattern.name(frame).empty(), "a parsed pattern named a frame with nothing");
    });
    volcast::fuzz::expect_only_input_errors([&] { (void)volcast::parse_frame_range(text); });
    volcast::fuzz::expect_only_input_errors([&] { (void)volcast::parse_frame_shard(text); });
    return 0;
}
