#include "util/memory_budget.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <limits>
#include <string>

#if defined(__unix__) || defined(__APPLE__)
#include <sys/resource.h>
#include <unistd.h>
#endif

namespace relume::detail {

namespace {

constexpr uint64_t kUnknown = std::numeric_limits<uint64_t>::max();

#if defined(__linux__)
// A "Key:   123 kB" line of /proc/self/status, in bytes; kUnknown if absent.
uint64_t procStatusBytes(const char* key) {
    std::ifstream in("/proc/self/status");
    std::string line;
    const std::string k = key;
    while (std::getline(in, line))
        if (line.compare(0, k.size(), k) == 0) {
            unsigned long long kb = 0;
            if (std::sscanf(line.c_str() + k.size(), "%llu", &kb) == 1)
                return uint64_t(kb) * 1024;
        }
    return kUnknown;
}
#endif

#if defined(__unix__) || defined(__APPLE__)
// What a resource limit leaves above `used` (kUnknown when unlimited or unreadable).
uint64_t roomUnder(int resource, uint64_t used) {
    rlimit lim{};
    if (::getrlimit(resource, &lim) != 0 || lim.rlim_cur == RLIM_INFINITY)
        return kUnknown;
    const uint64_t cap = uint64_t(lim.rlim_cur);
    if (used == kUnknown)
        return cap;
    return cap > used ? cap - used : 0;
}
#endif

} // namespace

uint64_t allocatableBytes() {
    uint64_t room = kUnknown;
#if defined(__unix__) || defined(__APPLE__)
    const long pages = ::sysconf(_SC_PHYS_PAGES), pageSize = ::sysconf(_SC_PAGESIZE);
    if (pages > 0 && pageSize > 0)
        room = uint64_t(pages) * uint64_t(pageSize);
#if defined(__linux__)
    room = std::min(room, roomUnder(RLIMIT_AS, procStatusBytes("VmSize:")));
    room = std::min(room, roomUnder(RLIMIT_DATA, procStatusBytes("VmData:")));
#else
    room = std::min(room, roomUnder(RLIMIT_AS, kUnknown));
#endif
#endif
    return room;
}

std::string byteText(uint64_t bytes) {
    const char* units[] = {"bytes", "KiB", "MiB", "GiB", "TiB", "PiB"};
    double v = double(bytes);
    int u = 0;
    while (v >= 1024.0 && u < 5) {
        v /= 1024.0;
        ++u;
    }
    char text[32];
    if (u == 0)
        std::snprintf(text, sizeof text, "%llu bytes", static_cast<unsigned long long>(bytes));
    else
        std::snprintf(text, sizeof text, v < 10 ? "%.1f %s" : "%.0f %s", v, units[u]);
    return text;
}

Status checkAllocation(uint64_t bytes, const std::string& what) {
    const uint64_t room = allocatableBytes();
    if (bytes <= room)
        return Status::ok();
    return Status::error(ErrorCode::Unsupported, what + " needs " + byteText(bytes) +
                                                     ", more than the " + byteText(room) +
                                                     " this process can allocate");
}

} // namespace relume::detail
