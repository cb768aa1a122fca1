// parallelFor on a persistent pool of worker threads (ours, not oneTBB: see parallel.h). A call
// is a job: the caller posts it, runs its indices itself as slot 0, and the pool's idle workers
// join it, each with the next free slot, until its slots (the threads asked for) are taken or
// its indices are all claimed. Indices are claimed from one atomic counter, so every result
// depends only on its index. A caller waits only for the workers that are inside its own job
// (running its items), never for the pool to be free: a parallelFor called from inside an item,
// or from several threads at once, cannot deadlock — at worst its caller runs it alone.
#include "relume/parallel.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <pthread.h>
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

namespace {

// The most workers the pool starts (a call asking for more threads shares them: its slots
// still number what it asked for, so its results do not change).
constexpr int kMaxWorkers = 63;

struct Job {
    const std::function<void(int, int)>* fn = nullptr;
    int n = 0, used = 0;
    std::atomic<int> next{0};
    std::atomic<bool> failed{false};
    int slots = 1;            // slots handed out (slot 0 is the caller's); under the pool's mutex
    int active = 0;           // workers inside the job; under the pool's mutex
    std::exception_ptr error; // the first exception, written by whoever set `failed`

    // Claims and runs indices until none is left (or an item failed).
    void run(int slot) {
        try {
            for (;;) {
                if (failed.load(std::memory_order_relaxed))
                    return;
                const int i = next.fetch_add(1, std::memory_order_relaxed);
                if (i >= n)
                    return;
                (*fn)(i, slot);
            }
        } catch (...) {
            // An exception must not escape a worker (std::terminate): the caller rethrows it.
            if (!failed.exchange(true))
                error = std::current_exception();
        }
    }
    bool open() const {
        return slots < used && next.load(std::memory_order_relaxed) < n &&
               !failed.load(std::memory_order_relaxed);
    }
};

class Pool {
public:
    void run(Job& job) {
        int workers = 0;
        {
            std::lock_guard lock(mutex_);
            const int want = std::min(job.used - 1, kMaxWorkers);
            while (int(workers_.size()) < want) {
                workers_.emplace_back([this] { workerLoop(); });
                workers_.back().detach();
            }
            queue_.push_back(&job);
            workers = int(workers_.size());
        }
        // Wake as many workers as the job has slots for (all of them if that is every one).
        if (job.used - 1 >= workers)
            work_.notify_all();
        else
            for (int i = 1; i < job.used; ++i)
                work_.notify_one();
        job.run(0);
        std::unique_lock lock(mutex_);
        std::erase(queue_, &job); // no one joins from here on
        done_.wait(lock, [&] { return job.active == 0; });
    }

private:
    std::mutex mutex_;
    std::condition_variable work_, done_;
    std::deque<Job*> queue_;           // jobs that take helpers, oldest first
    std::vector<std::thread> workers_; // detached: the pool lives as long as the process

    void workerLoop() {
        std::unique_lock lock(mutex_);
        for (;;) {
            work_.wait(lock, [&] { return !queue_.empty(); });
            Job* job = queue_.front();
            if (!job->open()) {
                queue_.pop_front(); // full, or nothing left to claim
                continue;
            }
            const int slot = job->slots++;
            if (!job->open())
                queue_.pop_front();
            ++job->active;
            lock.unlock();
            job->run(slot);
            lock.lock();
            // The caller may return (and the job go) as soon as it sees active at 0: this is
            // the worker's last use of it.
            if (--job->active == 0)
                done_.notify_all();
        }
    }
};

Pool* g_pool = nullptr;

Pool& pool() {
    // Never destroyed: workers may still be parked on it while the process exits. A forked
    // child has none of the parent's workers (and maybe a mutex held by one): it starts a pool
    // of its own.
    static const bool once = [] {
        g_pool = new Pool;
        pthread_atfork(nullptr, nullptr, [] { g_pool = new Pool; });
        return true;
    }();
    (void)once;
    return *g_pool;
}

} // namespace

void parallelFor(int n, int threads, const std::function<void(int index, int slot)>& fn) {
    if (n <= 0)
        return;
    const int used = std::min(resolveThreads(threads), n);
    if (used <= 1) {
        for (int i = 0; i < n; ++i)
            fn(i, 0);
        return;
    }
    Job job;
    job.fn = &fn;
    job.n = n;
    job.used = used;
    pool().run(job);
    if (job.error)
        std::rethrow_exception(job.error);
}

} // namespace relume
