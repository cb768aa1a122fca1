// Large zeroed float arrays without a page fault per 4 KiB page: on some virtual machines each
// first touch of fresh memory costs tens of microseconds, more than the work written into it
// (an encode's planes are hundreds of MB). Arrays of at least 4 MiB ask the kernel for
// transparent huge pages (a hint); arrays of at least 256 KiB are populated in one call before
// they are written.
#pragma once

#include <cstddef>
#include <vector>

namespace relume::detail {

// Prepares `bytes` of freshly allocated, untouched memory at `data` as above (nothing below
// 256 KiB); the contents stay undefined.
void prepareFresh(void* data, size_t bytes);

// v becomes `count` zeros (its old contents dropped), in fresh memory prepared as above.
void assignZeroed(std::vector<float>& v, size_t count);

} // namespace relume::detail
