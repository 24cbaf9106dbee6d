// A full disk on demand, for the end-to-end tests (LD_PRELOAD=libvolcast_fail_fsync.so): fsync on a file
// whose path contains VOLCAST_FAIL_FSYNC_MATCHING fails with ENOSPC, as a full disk (or an NFS server out of
// space) reports a write that the page cache had accepted. Tests run as root, where permissions cannot make
// a write fail; this can. The failure is chosen by name rather than by call count because frames are
// written on several threads, so the order of their fsync calls is not the order of the frames.
#include <dlfcn.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string>

extern "C" int fsync(int fd) {
    using Fsync = int (*)(int);
    static const auto real = reinterpret_cast<Fsync>(dlsym(RTLD_NEXT, "fsync"));
    static const char* const matching = std::getenv("VOLCAST_FAIL_FSYNC_MATCHING");
    if (matching && *matching) {
        char path[4096];
        const std::string link = "/proc/self/fd/" + std::to_string(fd);
        const ssize_t n = ::readlink(link.c_str(), path, sizeof path - 1);
        if (n > 0) {
            path[n] = '\0';
            if (std::strstr(path, matching)) {
                errno = ENOSPC;
                return -1;
            }
        }
    }
    return real(fd);
}
