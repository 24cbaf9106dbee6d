#pragma once
// What every end-to-end test needs: the real binary run as a shell runs it, and a scratch folder per test.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace volcast::e2e {

namespace fs = std::filesystem;

struct CliResult {
    int code = -1;
    std::string output;  // stdout and stderr together
};

// `env` is prefixed to the command line, e.g. "VK_ICD_FILENAMES=/nowhere.json".
inline CliResult run(const std::string& args, const std::string& env = "") {
    const std::string command =
        (env.empty() ? "" : "env " + env + " ") + std::string(VOLCAST_CLI) + " " + args + " 2>&1";
    CliResult r;
    FILE* pipe = popen(command.c_str(), "r");
    if (!pipe) return r;
    std::array<char, 4096> buffer;
    while (std::fgets(buffer.data(), int(buffer.size()), pipe)) r.output += buffer.data();
    const int status = pclose(pipe);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

class Cli : public ::testing::Test {
protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        dir_ = fs::temp_directory_path() / ("volcast-e2e-" + std::string(info->name()));
        fs::remove_all(dir_);
        fs::create_directories(dir_ / "out");
    }
    void TearDown() override { fs::remove_all(dir_); }

    fs::path write(const std::string& name, const std::string& text) {
        std::ofstream(dir_ / name, std::ios::binary) << text;
        return dir_ / name;
    }
    template <typename T>
    fs::path write_raw(const std::string& name, const std::vector<T>& voxels) {
        std::ofstream f(dir_ / name, std::ios::binary);
        f.write(reinterpret_cast<const char*>(voxels.data()), std::streamsize(voxels.size() * sizeof(T)));
        return dir_ / name;
    }
    bool out_is_empty() const { return fs::is_empty(dir_ / "out"); }

    fs::path dir_;
};

}  // namespace volcast::e2e
