// The worker: tagged requests coalesce (latest wins), a newer request stops a running one,
// foreground work pre-empts the background sweeps, cancellation reaches the core's progress
// contract; the sweep planner; the eigenimage reference; the session end to end.
#include "session/eigen_reference.h"
#include "session/studio_session.h"
#include "session/sweep_planner.h"
#include "session/task_runner.h"
#include "support/test_support.h"

#include <QSemaphore>
#include <QSignalSpy>
#include <QtTest>

#include <atomic>
#include <cmath>
#include <mutex>
#include <set>
#include <thread>

using namespace relume::ui;

class WorkerTest : public QObject {
    Q_OBJECT
private slots:
    void initTestCase() { test::setTestApplicationNames(); }

    void queuedRequestsWithOneTagCoalesce() {
        TaskRunner runner;
        QSemaphore gate;
        std::mutex m;
        std::vector<int> ran;
        runner.post("block", [&](TaskContext&) { gate.acquire(); });
        for (int i = 0; i < 10; ++i)
            runner.post("slider", [&, i](TaskContext&) {
                std::lock_guard lock(m);
                ran.push_back(i);
            });
        QSignalSpy idle(&runner, &TaskRunner::idle);
        gate.release();
        QVERIFY(idle.wait(5000));
        std::lock_guard lock(m);
        QCOMPARE(ran, std::vector<int>{9});
    }

    void newerRequestStopsTheRunningOne() {
        TaskRunner runner;
        std::atomic<bool> firstStarted{false}, firstSawCancel{false}, secondRan{false};
        runner.post("encode", [&](TaskContext& ctx) {
            firstStarted = true;
            for (int i = 0; i < 500 && !ctx.cancelled(); ++i)
                std::this_thread::sleep_for(std::chrono::milliseconds(10));
            firstSawCancel = ctx.cancelled();
        });
        QTRY_VERIFY_WITH_TIMEOUT(firstStarted.load(), 5000);
        runner.post("encode", [&](TaskContext&) { secondRan = true; });
        QTRY_VERIFY_WITH_TIMEOUT(secondRan.load(), 3000);
        QVERIFY(firstSawCancel.load());
    }

    void foregroundPreemptsBackground() {
        TaskRunner runner;
        std::atomic<bool> bgStarted{false}, bgCancelled{false}, fgRan{false};
        runner.post(
            "sweep",
            [&](TaskContext& ctx) {
                bgStarted = true;
                // The core's contract: progress() returns false once the task must stop.
                for (int i = 0; i < 500; ++i) {
                    if (!ctx.progress("pca", i / 500.0)) {
                        bgCancelled = true;
                        return;
                    }
                    std::this_thread::sleep_for(std::chrono::milliseconds(10));
                }
            },
            TaskPriority::Background);
        QTRY_VERIFY_WITH_TIMEOUT(bgStarted.load(), 5000);
        runner.post("encode", [&](TaskContext&) { fgRan = true; });
        QTRY_VERIFY_WITH_TIMEOUT(fgRan.load(), 3000);
        QVERIFY(bgCancelled.load());
    }

    void foregroundRunsBeforeQueuedBackground() {
        TaskRunner runner;
        QSemaphore gate;
        std::mutex m;
        std::vector<QString> order;
        auto record = [&](const char* n) {
            return [&, n](TaskContext&) {
                std::lock_guard lock(m);
                order.push_back(QString::fromLatin1(n));
            };
        };
        runner.post("block", [&](TaskContext&) { gate.acquire(); });
        runner.post("sweep", record("sweep"), TaskPriority::Background);
        runner.post("encode", record("encode"));
        QSignalSpy idle(&runner, &TaskRunner::idle);
        gate.release();
        QVERIFY(idle.wait(5000));
        std::lock_guard lock(m);
        QCOMPARE(order, (std::vector<QString>{"encode", "sweep"}));
    }

    void interactiveWaitsForARunningSweepAndRunsBeforeQueuedOnes() {
        TaskRunner runner;
        QSemaphore gate;
        std::atomic<bool> bgStarted{false}, bgCancelled{false};
        std::mutex m;
        std::vector<QString> order;
        runner.post(
            "sweep",
            [&](TaskContext& ctx) {
                bgStarted = true;
                gate.acquire();
                bgCancelled = ctx.cancelled();
                std::lock_guard lock(m);
                order.push_back(QStringLiteral("sweep"));
            },
            TaskPriority::Background);
        QTRY_VERIFY_WITH_TIMEOUT(bgStarted.load(), 5000);
        runner.post(
            "sweep2",
            [&](TaskContext&) {
                std::lock_guard lock(m);
                order.push_back(QStringLiteral("sweep2"));
            },
            TaskPriority::Background);
        runner.post(
            "original",
            [&](TaskContext&) {
                std::lock_guard lock(m);
                order.push_back(QStringLiteral("original"));
            },
            TaskPriority::Interactive);
        QSignalSpy idle(&runner, &TaskRunner::idle);
        gate.release();
        // (idle may come before a wait() would start: count it instead)
        QTRY_VERIFY_WITH_TIMEOUT(idle.count() > 0, 5000);
        QVERIFY(!bgCancelled.load()); // the sweep was not stopped
        std::lock_guard lock(m);
        QCOMPARE(order, (std::vector<QString>{"sweep", "original", "sweep2"}));
    }

    void relightingDoesNotWaitForTheWorker() {
        StudioSession session;
        session.setSweepsEnabled(false);
        session.setRequestedSettings(test::quickSettings(2));
        QSignalSpy encoded(&session, &StudioSession::encoded);
        session.openDataSet(test::tinyData(), QStringLiteral("tiny"));
        QVERIFY(encoded.wait(20000));
        // A long background job holds the main worker (as a sweep does) ...
        QSemaphore gate;
        std::atomic<bool> started{false}, stopped{false};
        session.runner().post(
            "sweep",
            [&](TaskContext& ctx) {
                started = true;
                while (!gate.tryAcquire(1, 5))
                    if (ctx.cancelled()) {
                        stopped = true;
                        return;
                    }
            },
            TaskPriority::Background);
        QTRY_VERIFY_WITH_TIMEOUT(started.load(), 5000);
        // ... and a relight is still answered, without stopping it.
        QSignalSpy relit(&session, &StudioSession::relit);
        RelightRequest r;
        r.id = 7;
        r.snapshot = session.current();
        relume::Light l;
        l.dir = Eigen::Vector3d(0, 0, 1);
        r.lights = {l};
        session.requestRelight(r);
        QVERIFY(relit.wait(10000));
        QCOMPARE(relit.first().at(0).toULongLong(), quint64(7));
        QVERIFY(!stopped.load());
        gate.release();
    }

    void cancelAllDropsQueuedForegroundAndStopsRunning() {
        TaskRunner runner;
        std::atomic<bool> started{false}, stopped{false}, queuedRan{false};
        runner.post("open", [&](TaskContext& ctx) {
            started = true;
            while (!ctx.cancelled())
                std::this_thread::sleep_for(std::chrono::milliseconds(5));
            stopped = true;
        });
        runner.post("encode", [&](TaskContext&) { queuedRan = true; });
        QTRY_VERIFY_WITH_TIMEOUT(started.load(), 5000);
        runner.cancelAll();
        QTRY_VERIFY_WITH_TIMEOUT(stopped.load(), 3000);
        QTRY_COMPARE_WITH_TIMEOUT(runner.pending(), 0, 3000);
        QVERIFY(!queuedRan.load());
    }

    void progressIsReportedAndThrottled() {
        TaskRunner runner;
        QSignalSpy spy(&runner, &TaskRunner::progressed);
        QSignalSpy idle(&runner, &TaskRunner::idle);
        runner.post("encode", [](TaskContext& ctx) {
            auto fn = ctx.progressFn();
            for (int i = 0; i <= 1000; ++i)
                fn("pca", i / 1000.0); // a tight loop: most reports are dropped
        });
        QVERIFY(idle.wait(5000));
        QTRY_VERIFY(spy.count() >= 2); // the first and the final report at least
        QVERIFY(spy.count() < 200);
        QCOMPARE(spy.last().at(2).toDouble(), 1.0);
        QCOMPARE(spy.last().at(1).toString(), QStringLiteral("pca"));
    }

    void destructionStopsARunningTask() {
        std::atomic<bool> started{false}, sawCancel{false};
        QElapsedTimer t;
        {
            TaskRunner runner;
            runner.post("encode", [&](TaskContext& ctx) {
                started = true;
                while (!ctx.cancelled())
                    std::this_thread::sleep_for(std::chrono::milliseconds(5));
                sawCancel = true;
            });
            QTRY_VERIFY_WITH_TIMEOUT(started.load(), 5000);
            t.start();
        }
        QVERIFY(sawCancel.load());
        QVERIFY(t.elapsed() < 2000);
    }

    void coarseToFineVisitsEveryIndexOnce() {
        QCOMPARE(coarseToFineOrder(5), (std::vector<int>{0, 4, 2, 1, 3}));
        QCOMPARE(coarseToFineOrder(1), std::vector<int>{0});
        QVERIFY(coarseToFineOrder(0).empty());
        for (int n : {2, 7, 12}) {
            auto o = coarseToFineOrder(n);
            QCOMPARE(int(o.size()), n);
            std::sort(o.begin(), o.end());
            for (int i = 0; i < n; ++i)
                QCOMPARE(o[size_t(i)], i);
        }
    }

    void plannerCoversEveryAxisThenStops() {
        relume::EncodeSettings cur = test::paperSettings(4); // axes k, R_B, R_A
        QSet<QString> done;
        int steps = 0, perAxis[3] = {0, 0, 0};
        std::vector<SweepAxis> firstThree;
        while (auto p =
                   nextSweepPoint(cur, 10, [&](const QString& k) { return done.contains(k); })) {
            QVERIFY(!done.contains(settingsKey(p->settings)));
            QCOMPARE(axisValue(p->settings, p->axis), p->value);
            done.insert(settingsKey(p->settings));
            ++perAxis[int(p->axis)];
            if (firstThree.size() < 3)
                firstThree.push_back(p->axis);
            QVERIFY(++steps < 100);
        }
        // Every value of every axis once; the current settings lie on all three curves.
        const int nk = int(sweepValues(SweepAxis::K, 10).size());
        const int nb = int(sweepValues(SweepAxis::RateEigen, 10).size());
        const int na = int(sweepValues(SweepAxis::RateCoeff, 10).size());
        QCOMPARE(nk, 7); // 1 2 3 4 6 8 10
        QCOMPARE(perAxis[0] + perAxis[1] + perAxis[2], nk + nb + na - 2);
        QVERIFY(perAxis[0] >= nk - 1 && perAxis[1] >= nb - 1 && perAxis[2] >= na - 1);
        // The axes take turns at the start.
        QCOMPARE(int(std::set<SweepAxis>(firstThree.begin(), firstThree.end()).size()), 3);
    }

    void plannerSweepsTheQualityUnderRd() {
        relume::EncodeSettings cur = test::quickSettings(4); // profile rd: axes k and quality
        QCOMPARE(sweepAxes(cur), (std::vector<SweepAxis>{SweepAxis::K, SweepAxis::Quality}));
        QSet<QString> done;
        int perAxis[kSweepAxes] = {0, 0, 0, 0};
        std::vector<SweepAxis> firstTwo;
        int steps = 0;
        while (auto p =
                   nextSweepPoint(cur, 10, [&](const QString& k) { return done.contains(k); })) {
            QVERIFY(!done.contains(settingsKey(p->settings)));
            QCOMPARE(axisValue(p->settings, p->axis), p->value);
            QCOMPARE(p->settings.profile, relume::Profile::Rd);
            done.insert(settingsKey(p->settings));
            ++perAxis[int(p->axis)];
            if (firstTwo.size() < 2)
                firstTwo.push_back(p->axis);
            QVERIFY(++steps < 100);
        }
        // Under rd k stops at the lights - 1 (maxK 10: up to 9).
        const int nk = int(sweepValues(cur, SweepAxis::K, 10).size());
        const int nq = int(sweepValues(cur, SweepAxis::Quality, 10).size());
        QCOMPARE(nk, 6);                                 // 1 2 3 4 6 8
        QCOMPARE(perAxis[int(SweepAxis::RateEigen)], 0); // rd has no rates to sweep
        QCOMPARE(perAxis[int(SweepAxis::RateCoeff)], 0);
        // The current settings (k 4, quality 38) lie on both curves: one point for both.
        QCOMPARE(perAxis[int(SweepAxis::K)] + perAxis[int(SweepAxis::Quality)], nk + nq - 1);
        QVERIFY(perAxis[int(SweepAxis::Quality)] >= nq - 1);
        QCOMPARE(int(std::set<SweepAxis>(firstTwo.begin(), firstTwo.end()).size()), 2);
    }

    void eigenReferenceMatchesTheEncoderBeforeQuantisation_data() {
        QTest::addColumn<bool>("rd");
        QTest::newRow("paper") << false;
        QTest::newRow("rd") << true;
    }

    void eigenReferenceMatchesTheEncoderBeforeQuantisation() {
        QFETCH(bool, rd);
        const auto data = test::tinyData();
        auto s = test::paperSettings(3);
        s.rates.eigen = 8.0; // fine quantisation: after ~ before
        if (rd) {
            // Rd codes stored values and unit eigenvectors; every block keeps k with a fixed
            // rank.
            s = test::quickSettings(3);
            s.quality = 56.0;
            s.rank = relume::RankMode::Fixed;
        }
        const auto snap = test::encodeSnapshot(*data, s);
        QVERIFY(snap);
        const auto ref = computeEigenReference(*data, s);
        QVERIFY(ref.isOk());
        QCOMPARE(ref->components, snap->model->components());
        QCOMPARE(ref->eigenYcc.size(), snap->model->eigenYcc.size());
        double se = 0, energy = 0;
        for (size_t i = 0; i < ref->eigenYcc.size(); ++i) {
            const double d = double(ref->eigenYcc[i]) - snap->model->eigenYcc[i];
            se += d * d;
            energy += double(ref->eigenYcc[i]) * ref->eigenYcc[i];
        }
        QVERIFY(energy > 0);
        // Same blocks, same PCA, same signs: the difference is the quantisation only.
        QVERIFY2(se < 0.01 * energy,
                 qPrintable(QStringLiteral("relative error %1").arg(se / energy)));
    }

    void eigenReferenceHonoursCancel() {
        const auto data = test::tinyData();
        const auto r = computeEigenReference(*data, test::quickSettings(3),
                                             [](std::string_view, double) { return false; });
        QVERIFY(!r.isOk());
        QCOMPARE(r.status().code(), relume::ErrorCode::Cancelled);
    }

    void sessionEncodesAndTheLatestRequestWins() {
        StudioSession session;
        session.setSweepsEnabled(false);
        session.setRequestedSettings(test::quickSettings(2));
        QSignalSpy encoded(&session, &StudioSession::encoded);
        session.openDataSet(test::tinyData(), QStringLiteral("tiny"));
        QVERIFY(encoded.wait(20000));
        QVERIFY(session.current());
        QCOMPARE(session.current()->settings.k, 2);
        QVERIFY(session.current()->psnr() > 15.0);
        encoded.clear();
        // A dragged slider: many requests in a row.
        for (int k = 3; k <= 8; ++k) {
            auto s = test::quickSettings(k);
            session.requestEncode(s);
        }
        QTRY_VERIFY_WITH_TIMEOUT(!session.encodePending(), 30000);
        QCOMPARE(session.current()->settings.k, 8);
        QVERIFY(encoded.count() >= 1);
        QVERIFY(encoded.count() < 6); // superseded requests were dropped or stopped
    }

    void cancelStopsARunningEncode() {
        StudioSession session;
        session.setSweepsEnabled(false);
        auto s = test::quickSettings(9);
        s.threads = 1;
        session.setRequestedSettings(s);
        QSignalSpy encoded(&session, &StudioSession::encoded);
        QSignalSpy progress(&session, &StudioSession::progressed);
        QSignalSpy failed(&session, &StudioSession::failed);
        session.openDataSet(test::tinyData(128, 128, 10, 12), QStringLiteral("sample"));
        // Cancel as soon as the encoder reports progress.
        QTRY_VERIFY_WITH_TIMEOUT(session.encodePending() && progress.count() > 1, 20000);
        QElapsedTimer t;
        t.start();
        session.cancel();
        QVERIFY(!session.encodePending());
        QTRY_COMPARE_WITH_TIMEOUT(session.runner().pending(), 0, 5000);
        QVERIFY2(t.elapsed() < 3000, qPrintable(QString::number(t.elapsed())));
        QTest::qWait(100);
        QCOMPARE(encoded.count(), 0); // the cancelled encode delivered nothing
        QCOMPARE(failed.count(), 0);  // and a cancel is not an error
        // The next request encodes normally.
        session.requestEncode(test::quickSettings(2));
        QVERIFY(encoded.wait(20000));
        QCOMPARE(session.current()->settings.k, 2);
    }

    void sessionReportsABadPath() {
        StudioSession session;
        QSignalSpy failed(&session, &StudioSession::failed);
        session.openPath(QStringLiteral("/nonexistent/relume/nothing.lp"));
        QVERIFY(failed.wait(10000));
        QVERIFY(failed.first().at(1).toString().contains(QStringLiteral("nothing")));
        QVERIFY(!session.isOpen());
        QVERIFY(!session.loading());
    }

    void sessionSweepsFillThePlots() {
        StudioSession session;
        session.setRequestedSettings(test::quickSettings(2));
        QSignalSpy points(&session, &StudioSession::sweepPointReady);
        session.openDataSet(test::tinyData(32, 32, 3, 4), QStringLiteral("tiny"));
        QTRY_VERIFY_WITH_TIMEOUT(points.count() >= 6, 60000);
        for (const auto& args : points) {
            const auto p = args.at(0).value<SweepPoint>();
            QVERIFY(p.psnr > 0);
            QVERIFY(p.bytes > 0);
        }
    }
};

QTEST_GUILESS_MAIN(WorkerTest)
#include "test_ui_worker.moc"
