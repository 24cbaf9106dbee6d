#include "gpu/device_choice.h"

#include <algorithm>
#include <cctype>
#include <charconv>

#include "core/text.h"

namespace volcast::gpu {
namespace {

int rank(DeviceKind kind) {
    switch (kind) {
        case DeviceKind::discrete_gpu:
            return 0;
        case DeviceKind::integrated_gpu:
            return 1;
        case DeviceKind::virtual_gpu:
            return 2;
        case DeviceKind::other:
            return 3;
        case DeviceKind::cpu:
            return 4;
    }
    return 5;
}

bool is_gpu(DeviceKind kind) {
    return kind == DeviceKind::discrete_gpu || kind == DeviceKind::integrated_gpu || kind == DeviceKind::virtual_gpu;
}

}  // namespace

std::string to_string(DeviceKind kind) {
    switch (kind) {
        case DeviceKind::discrete_gpu:
            return "discrete GPU";
        case DeviceKind::integrated_gpu:
            return "integrated GPU";
        case DeviceKind::virtual_gpu:
            return "virtual GPU";
        case DeviceKind::cpu:
            return "CPU";
        case DeviceKind::other:
            return "other";
    }
    return "unknown";
}

DeviceChoice choose_device(const std::vector<DeviceCandidate>& candidates, const std::string& selector) {
    DeviceChoice choice;
    const std::string wanted = ascii_lowercase(selector);
    std::uint32_t wanted_index = 0;
    const auto [end, ec] = std::from_chars(wanted.data(), wanted.data() + wanted.size(), wanted_index);
    const bool by_index = !wanted.empty() && ec == std::errc() && end == wanted.data() + wanted.size();

    // First pass: does each candidate pass the selector and the requirements?
    std::vector<bool> eligible;
    for (const DeviceCandidate& c : candidates) {
        DeviceVerdict verdict{c, false, ""};
        bool ok = true;
        if (!c.unsuitable_reason.empty()) {
            verdict.reason = "unsuitable: " + c.unsuitable_reason;
            ok = false;
        } else if (by_index && c.index != wanted_index) {
            verdict.reason = "not device " + selector;
            ok = false;
        } else if (wanted == "cpu" && c.kind != DeviceKind::cpu) {
            verdict.reason = "not a CPU device";
            ok = false;
        } else if (wanted == "gpu" && !is_gpu(c.kind)) {
            verdict.reason = "not a GPU";
            ok = false;
        } else if (!wanted.empty() && !by_index && wanted != "cpu" && wanted != "gpu" &&
                   ascii_lowercase(c.name).find(wanted) == std::string::npos) {
            verdict.reason = "name does not contain \"" + selector + "\"";
            ok = false;
        }
        eligible.push_back(ok);
        choice.verdicts.push_back(std::move(verdict));
    }

    // Second pass: the best-ranked eligible device wins; ties go to the lower index.
    for (std::size_t i = 0; i < candidates.size(); ++i) {
        if (!eligible[i]) continue;
        if (choice.chosen < 0 || rank(candidates[i].kind) < rank(candidates[std::size_t(choice.chosen)].kind))
            choice.chosen = int(i);
    }
    for (std::size_t i = 0; i < candidates.size(); ++i) {
        if (!eligible[i]) continue;
        DeviceVerdict& v = choice.verdicts[i];
        if (int(i) == choice.chosen) {
            v.chosen = true;
            v.reason = selector.empty()
                           ? "chosen: the best-ranked suitable device (" + to_string(v.candidate.kind) + ")"
                           : "chosen: matches the selector \"" + selector + "\"";
        } else {
            const DeviceCandidate& best = candidates[std::size_t(choice.chosen)];
            v.reason = "not chosen: " + std::string(rank(v.candidate.kind) > rank(best.kind)
                                                        ? "a " + to_string(best.kind) + " ranks higher"
                                                        : "an earlier device of the same kind was chosen");
        }
    }
    return choice;
}

}  // namespace volcast::gpu
