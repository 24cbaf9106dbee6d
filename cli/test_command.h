#pragma once
// `volcast test DIR...`: golden-image tests. A case is a folder holding scene.json, ref/ (the blessed image
// of every frame, AOVs as their channels) and optionally tolerance.json; DIR is a case or a folder of them.
// Each case is rendered to CASE/actual/, compared frame by frame with ref/ (compare/image_compare.h), and
// reported; a failing case keeps actual/ and a false-colour diff/ beside ref/, a passing one leaves
// nothing. --update blesses what it renders as ref/; --junit writes JUnit XML for CI.
#include <optional>
#include <string>
#include <vector>

namespace volcast::cli {

struct TestRequest {
    std::vector<std::string> paths;
    bool update = false;
    std::optional<std::string> junit;
    unsigned jobs = 1;            // cases rendered at once
    std::string device_selector;  // --device
};

// Exit codes: 0 every case passed (or was blessed), 3 one failed, 2 bad input (thrown as InputError: no
// case found, an unreadable tolerance.json is a failing case instead).
int run_test(const TestRequest& request);

}  // namespace volcast::cli
