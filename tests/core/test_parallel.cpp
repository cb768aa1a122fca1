#include "relume/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

using namespace relume;

TEST(Parallel, VisitsEveryIndexExactlyOnce) {
    for (int threads : {0, 1, 2, 3, 8}) {
        for (int n : {0, 1, 2, 5, 1000}) {
            std::vector<std::atomic<int>> hits(size_t(std::max(n, 1)));
            parallelFor(n, threads, [&](int i, int) { hits[size_t(i)].fetch_add(1); });
            for (int i = 0; i < n; ++i)
                EXPECT_EQ(hits[size_t(i)].load(), 1) << "n " << n << " threads " << threads;
        }
    }
}

TEST(Parallel, SlotsStayBelowTheThreadsUsed) {
    std::atomic<int> maxSlot{-1};
    parallelFor(200, 3, [&](int, int slot) {
        int seen = maxSlot.load();
        while (slot > seen && !maxSlot.compare_exchange_weak(seen, slot)) {
        }
    });
    EXPECT_LT(maxSlot.load(), 3);
    EXPECT_GE(maxSlot.load(), 0);

    // Fewer items than threads: no more threads than items.
    std::atomic<int> bad{0};
    parallelFor(2, 8, [&](int, int slot) {
        if (slot >= 2)
            bad.fetch_add(1);
    });
    EXPECT_EQ(bad.load(), 0);
}

TEST(Parallel, OneThreadRunsInlineInOrder) {
    const auto caller = std::this_thread::get_id();
    std::vector<int> order;
    bool allInline = true;
    parallelFor(10, 1, [&](int i, int slot) {
        order.push_back(i);
        allInline = allInline && std::this_thread::get_id() == caller && slot == 0;
    });
    EXPECT_TRUE(allInline);
    EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
}

TEST(Parallel, ResolvesThreadCounts) {
    EXPECT_GE(hardwareThreads(), 1);
    EXPECT_EQ(resolveThreads(0), hardwareThreads());
    EXPECT_EQ(resolveThreads(-4), hardwareThreads());
    EXPECT_EQ(resolveThreads(3), 3);
}

TEST(Parallel, ResultsIndependentOfThreadCount) {
    auto run = [](int threads) {
        std::vector<double> out(500);
        parallelFor(500, threads, [&](int i, int) { out[size_t(i)] = i * 0.5 + 1.0 / (i + 1); });
        return out;
    };
    EXPECT_EQ(run(1), run(2));
    EXPECT_EQ(run(1), run(5));
}

TEST(Parallel, AnExceptionReachesTheCaller) {
    EXPECT_THROW(parallelFor(100, 2,
                             [](int i, int) {
                                 if (i == 37)
                                     throw std::runtime_error("boom");
                             }),
                 std::runtime_error);
}

// The pool's contract beyond the plain loop: nested calls, several callers at once, a slot
// held by one item at a time, and the same workers serving call after call.

TEST(Parallel, NestedCallsFinishAndVisitEveryIndex) {
    constexpr int outer = 6, inner = 40, innermost = 5;
    std::vector<std::atomic<int>> hits(size_t(outer * inner * innermost));
    parallelFor(outer, 2, [&](int i, int) {
        parallelFor(inner, 3, [&](int j, int) {
            parallelFor(innermost, 2, [&](int k, int) {
                hits[size_t((i * inner + j) * innermost + k)].fetch_add(1);
            });
        });
    });
    for (size_t i = 0; i < hits.size(); ++i)
        ASSERT_EQ(hits[i].load(), 1) << "index " << i;
}

TEST(Parallel, ASlotRunsOneItemAtATime) {
    // Items use their slot's scratch: two items on one slot at once would corrupt it.
    for (int threads : {2, 3, 8}) {
        std::vector<std::atomic<bool>> busy(static_cast<size_t>(threads));
        std::atomic<int> clashes{0}, bad{0};
        parallelFor(64, threads, [&](int i, int slot) {
            if (slot < 0 || slot >= threads) {
                bad.fetch_add(1);
                return;
            }
            if (busy[size_t(slot)].exchange(true))
                clashes.fetch_add(1);
            // A nested call from inside the item must not hand this thread another outer item.
            std::atomic<int> sum{0};
            parallelFor(8, 2, [&](int j, int) { sum.fetch_add(j); });
            if (sum.load() != 28)
                bad.fetch_add(1);
            std::this_thread::sleep_for(std::chrono::microseconds(50 + 10 * (i % 3)));
            busy[size_t(slot)].store(false);
        });
        EXPECT_EQ(clashes.load(), 0) << "threads " << threads;
        EXPECT_EQ(bad.load(), 0) << "threads " << threads;
    }
}

TEST(Parallel, SeveralCallersAtOnce) {
    constexpr int callers = 4, calls = 50, n = 37;
    std::atomic<int> wrong{0};
    std::vector<std::thread> ts;
    for (int c = 0; c < callers; ++c)
        ts.emplace_back([&, c] {
            for (int r = 0; r < calls; ++r) {
                std::vector<int> out(size_t(n), -1);
                parallelFor(n, 2 + c % 2, [&](int i, int) { out[size_t(i)] = i * (c + 1); });
                for (int i = 0; i < n; ++i)
                    if (out[size_t(i)] != i * (c + 1))
                        wrong.fetch_add(1);
            }
        });
    for (auto& t : ts)
        t.join();
    EXPECT_EQ(wrong.load(), 0);
}

TEST(Parallel, AnExceptionFromANestedCallReachesTheOuterCaller) {
    std::atomic<int> started{0};
    EXPECT_THROW(parallelFor(4, 2,
                             [&](int i, int) {
                                 started.fetch_add(1);
                                 parallelFor(20, 2, [&](int j, int) {
                                     if (i == 2 && j == 13)
                                         throw std::logic_error("inner");
                                 });
                             }),
                 std::logic_error);
    // The pool still works afterwards.
    std::atomic<int> count{0};
    parallelFor(100, 2, [&](int, int) { count.fetch_add(1); });
    EXPECT_EQ(count.load(), 100);
}

namespace {
thread_local int tCallsJoined = 0;
}

TEST(Parallel, WorkersServeCallAfterCall) {
    // Each call's items take a while, so a second thread joins; a persistent worker has joined
    // several calls (a thread started per call would have joined one).
    std::atomic<int> most{0};
    for (int call = 0; call < 70; ++call) { // more calls than the pool has workers
        std::atomic<bool> counted{false};
        parallelFor(8, 2, [&](int, int slot) {
            if (slot != 0 && !counted.exchange(true)) {
                const int joined = ++tCallsJoined;
                int seen = most.load();
                while (joined > seen && !most.compare_exchange_weak(seen, joined)) {
                }
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        });
    }
    EXPECT_GE(most.load(), 2);
}
