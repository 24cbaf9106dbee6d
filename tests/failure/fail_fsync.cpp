// A full disk on demand, for the end-to-end tests (LD_PRELOAD=libvolcast_fail_fsync.so): the first
// VOLCAST_FAIL_FSYNC_AFTER calls to fsync succeed, every later one fails with ENOSPC, as a full disk (or
// an NFS server out of space) reports a write that the page cache had accepted. Tests run as root, where
// permissions cannot make a write fail; this can.
#include <dlfcn.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>

namespace {

std::atomic<long> calls{0};

long allowed() {
    static const long n = [] {
        const char* text = std::getenv("VOLCAST_FAIL_FSYNC_AFTER");
        return text ? std::atol(text) : -1L;
    }();
    return n;
}

}  // namespace

extern "C" int fsync(int fd) {
    using Fsync = int (*)(int);
    static const auto real = reinterpret_cast<Fsync>(dlsym(RTLD_NEXT, "fsync"));
    const long n = allowed();
    if (n >= 0 && calls.fetch_add(1) >= n) {
        errno = ENOSPC;
        return -1;
    }
    return real(fd);
}
