// A minimal parallel-for over [0, n) with a fixed number of threads. Work items are claimed
// dynamically, but every item's result must depend only on its index, so output is identical
// for any thread count.
#pragma once

#include <functional>

namespace relume {

int hardwareThreads();
// threads <= 0: hardwareThreads(). fn(index, threadSlot), threadSlot < number of threads used.
void parallelFor(int n, int threads, const std::function<void(int index, int slot)>& fn);
int resolveThreads(int threads);

} // namespace relume
