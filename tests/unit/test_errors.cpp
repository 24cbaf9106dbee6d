// The one table from an error's type to its exit code and message (cli/errors.h).
#include <gtest/gtest.h>

#include <new>
#include <stdexcept>

#include "cli/errors.h"
#include "core/error.h"

namespace volcast {
namespace {

TEST(ErrorTable, EachTypeHasItsExitCode) {
    EXPECT_EQ(cli::judge(SceneError("s.json:3:9", "/render/step", "must be > 0")).exit_code, 2);
    EXPECT_EQ(cli::judge(SceneError("s.json:3:9", "/render/step", "must be > 0")).message,
              "s.json:3:9: /render/step: must be > 0");
    EXPECT_EQ(cli::judge(VolumeError("v.nii", 344, "bad magic")).message, "v.nii: byte 344: bad magic");
    EXPECT_EQ(cli::judge(VolumeError("v.nii", 344, "bad magic")).exit_code, 2);
    EXPECT_EQ(cli::judge(InputError("x")).exit_code, 2);
    EXPECT_EQ(cli::judge(RuntimeError("x")).exit_code, 1);
    EXPECT_EQ(cli::judge(OutputError("out/a.exr", "cannot write image: disk full")).exit_code, 1);
    EXPECT_EQ(cli::judge(std::bad_alloc()).exit_code, 1);
    EXPECT_EQ(cli::judge(std::logic_error("oops")).message, "internal: oops");
    EXPECT_EQ(cli::judge(Interrupted(2)).exit_code, 130);
    EXPECT_EQ(cli::judge(Interrupted(15)).exit_code, 143);
}

TEST(ErrorTable, TheCliPhrasesTheHintsForItsOwnOptions) {
    EXPECT_EQ(
        cli::judge(UsageError(UsageError::Subject::frame_range, "5-2", "the first frame is after the last")).message,
        "--frames 5-2: the first frame is after the last");
    EXPECT_EQ(cli::judge(UsageError(UsageError::Subject::shard, "4/4", "too far")).message, "--shard 4/4: too far");
    const auto none = cli::judge(DeviceError(DeviceError::Kind::none_fits, "no Vulkan device fits"));
    EXPECT_EQ(none.exit_code, 1);
    EXPECT_NE(none.message.find("volcast devices"), std::string::npos) << none.message;
    EXPECT_NE(cli::judge(DeviceError(DeviceError::Kind::out_of_memory, "x")).message.find("another --device"),
              std::string::npos);
    EXPECT_EQ(cli::judge(DeviceError(DeviceError::Kind::no_driver, "no Vulkan device found")).message,
              "no Vulkan device found");
}

}  // namespace
}  // namespace volcast
