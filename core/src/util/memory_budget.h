// How much memory this process may still allocate, so that a reader which believes a file's
// declared sizes can refuse an impossible decode with a message instead of std::bad_alloc.
#pragma once

#include "relume/status.h"

#include <cstdint>
#include <string>

namespace relume::detail {

// The smallest of: the machine's physical memory, and what RLIMIT_AS / RLIMIT_DATA leave above
// the process's current use. UINT64_MAX where nothing can be read.
uint64_t allocatableBytes();

// "1.5 GiB", "312 MiB", "4.0 KiB".
std::string byteText(uint64_t bytes);

// Ok when `bytes` fit in allocatableBytes(); otherwise an Unsupported error naming `what`, the need
// and the room, e.g. "decoding this bundle (a 16384x16384 image, 9 components) needs 38 GiB,
// more than the 2.0 GiB this process can allocate".
Status checkAllocation(uint64_t bytes, const std::string& what);

} // namespace relume::detail
