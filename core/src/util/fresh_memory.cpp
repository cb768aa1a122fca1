#include "util/fresh_memory.h"

#include <cstdint>

#ifdef __linux__
#include <sys/mman.h>
#endif

namespace relume::detail {

void assignZeroed(std::vector<float>& v, size_t count) {
    v.clear();
    v.shrink_to_fit();
    v.reserve(count);
#ifdef __linux__
    constexpr uintptr_t kHuge = uintptr_t(1) << 21, kPage = 4096;
    const uintptr_t begin = uintptr_t(v.data()), end = begin + count * sizeof(float);
    if (count * sizeof(float) >= 2 * kHuge) {
        const uintptr_t a = (begin + kHuge - 1) & ~(kHuge - 1), b = end & ~(kHuge - 1);
        if (b > a)
            (void)madvise(reinterpret_cast<void*>(a), b - a, MADV_HUGEPAGE);
#ifdef MADV_POPULATE_WRITE
        const uintptr_t p = (begin + kPage - 1) & ~(kPage - 1), q = end & ~(kPage - 1);
        if (q > p)
            (void)madvise(reinterpret_cast<void*>(p), q - p, MADV_POPULATE_WRITE);
#endif
    }
#endif
    v.resize(count);
}

} // namespace relume::detail
