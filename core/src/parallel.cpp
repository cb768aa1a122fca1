// parallelFor: a fixed set of std::threads claims indices from one atomic counter. No pool: the
// jobs Relume runs are long enough that starting threads costs nothing measurable.
#include "relume/parallel.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <thread>
#include <vector>

namespace relume {

int hardwareThreads() {
    unsigned n = std::thread::hardware_concurrency();
    return n == 0 ? 1 : int(n);
}

int resolveThreads(int threads) {
    return threads <= 0 ? hardwareThreads() : threads;
}

void parallelFor(int n, int threads, const std::function<void(int index, int slot)>& fn) {
    if (n <= 0)
        return;
    const int used = std::min(resolveThreads(threads), n);
    if (used <= 1) {
        for (int i = 0; i < n; ++i)
            fn(i, 0);
        return;
    }
    std::atomic<int> next{0};
    // An exception from fn must not escape a worker (std::terminate); keep the first one and
    // rethrow it on the calling thread once every worker has stopped.
    std::exception_ptr firstError;
    std::atomic<bool> failed{false};
    auto work = [&](int slot) {
        try {
            for (;;) {
                if (failed.load(std::memory_order_relaxed))
                    return;
                int i = next.fetch_add(1, std::memory_order_relaxed);
                if (i >= n)
                    return;
                fn(i, slot);
            }
        } catch (...) {
            if (!failed.exchange(true))
                firstError = std::current_exception();
        }
    };
    std::vector<std::thread> workers;
    workers.reserve(size_t(used - 1));
    for (int slot = 1; slot < used; ++slot)
        workers.emplace_back(work, slot);
    work(0);
    for (auto& t : workers)
        t.join();
    if (firstError)
        std::rethrow_exception(firstError);
}

} // namespace relume
