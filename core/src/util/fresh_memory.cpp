#include "util/fresh_memory.h"

#include <cstdint>

#ifdef __linux__
#include <sys/mman.h>
#endif

namespace relume::detail {

void prepareFresh(void* data, size_t bytes) {
#ifdef __linux__
    constexpr uintptr_t kHuge = uintptr_t(1) << 21, kPage = 4096;
    constexpr size_t kPopulateFrom = size_t(1) << 18; // 256 KiB: 64 faults in one call
    const uintptr_t begin = uintptr_t(data), end = begin + bytes;
    if (bytes >= 2 * kHuge) {
        const uintptr_t a = (begin + kHuge - 1) & ~(kHuge - 1), b = end & ~(kHuge - 1);
        if (b > a)
            (void)madvise(reinterpret_cast<void*>(a), b - a, MADV_HUGEPAGE);
    }
#ifdef MADV_POPULATE_WRITE
    if (bytes >= kPopulateFrom) {
        const uintptr_t p = (begin + kPage - 1) & ~(kPage - 1), q = end & ~(kPage - 1);
        if (q > p)
            (void)madvise(reinterpret_cast<void*>(p), q - p, MADV_POPULATE_WRITE);
    }
#endif
#else
    (void)data;
    (void)bytes;
#endif
}

void assignZeroed(std::vector<float>& v, size_t count) {
    v.clear();
    v.shrink_to_fit();
    v.reserve(count);
    prepareFresh(v.data(), count * sizeof(float));
    v.resize(count);
}

} // namespace relume::detail
