#pragma once
// Shared by the fuzz targets: each defines LLVMFuzzerTestOneInput and is linked either with libFuzzer
// (scripts/fuzz.sh: clang, ASan + UBSan, coverage-guided) or with replay_main.cpp (the normal build: ctest
// runs every seed and every past finding through it, so a finding fixed stays fixed).
//
// The contract each target checks: bad input is an InputError (what the CLI reports with exit code 2);
// anything else escaping, a crash, a sanitizer report, a hang or an allocation past the fuzzer's memory
// limit is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string_view>

#include "core/error.h"

namespace volcast::fuzz {

inline std::string_view text_of(const std::uint8_t* data, std::size_t size) {
    return {reinterpret_cast<const char*>(data), size};
}

// Runs `body`; an InputError is the expected answer to bad input, anything else aborts (a finding).
template <typename Body>
void expect_only_input_errors(Body&& body) {
    try {
        body();
    } catch (const InputError&) {
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fuzz: not an InputError: %s\n", e.what());
        std::abort();
    }
}

// A check of what a target computed; a failure is a finding.
inline void require(bool condition, const char* what) {
    if (!condition) {
        std::fprintf(stderr, "fuzz: %s\n", what);
        std::abort();
    }
}

}  // namespace volcast::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
