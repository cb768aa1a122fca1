#include "relume/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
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
