// A minimal parallel-for over [0, n) with a fixed number of threads. Work items are claimed
// dynamically, but every item's result must depend only on its index, so output is identical
// for any thread count.
//
// The threads come from a persistent pool (started on first use, grown to the largest count
// asked for, at most 63 workers besides the callers; never stopped), so a call costs a wake-up, not
// a thread start: per-frame relighting calls it every frame. Our own small pool rather than
// oneTBB's: the contract below (a slot per participating thread, < threads, that the item may use
// for scratch) needs every thread to run one call's items only while it is inside that call; TBB's
// work stealing lets a thread blocked in a nested parallel_for run another item of the outer
// loop on the same slot unless every call is isolated, and it keeps its own thread count.
#pragma once

#include <functional>

namespace relume {

int hardwareThreads();
// threads <= 0: hardwareThreads(). fn(index, threadSlot), threadSlot < min(threads, n); one
// thread runs one index at a time on its slot. threads == 1 (or n == 1): inline on the caller,
// in order. The caller takes part (slot 0). An exception from fn stops the claiming of further
// indices and the first one is rethrown on the caller once every item under way has ended.
// Calls may nest (fn may call parallelFor) and may come from several threads at once.
void parallelFor(int n, int threads, const std::function<void(int index, int slot)>& fn);
int resolveThreads(int threads);

} // namespace relume
