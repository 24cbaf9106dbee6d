#pragma once
// `volcast compare A B`: two images, or two sequences frame by frame (two folders, matched by file name,
// or two frame patterns such as out/f_%04d.exr, matched by frame number).
#include <optional>
#include <string>
#include <vector>

#include "compare/image_compare.h"

namespace volcast::cli {

struct CompareRequest {
    std::string a, b;
    compare::Thresholds thresholds;
    std::vector<std::string> channels;  // empty: all of the first image's
    std::optional<std::string> diff;    // a PNG (one pair), or a folder (sequences)
    bool json = false;
};

// Exit codes: 0 pass (or only warnings), 3 a failure threshold crossed, 2 bad input (thrown as InputError).
int run_compare(const CompareRequest& request);

}  // namespace volcast::cli
