#include "session/studio_session.h"

#include "session/eigen_reference.h"
#include "session/snapshot_builder.h"
#include "session/sweep_planner.h"
#include "session/tiled_snapshot.h"

#include "relume/bundle_format.h"
#include "relume/dataset.h"
#include "relume/file_util.h"
#include "relume/rate_control.h"
#include "relume/sample_scene.h"

#include <QElapsedTimer>
#include <QFile>
#include <QPointer>

#include <algorithm>
#include <cstring>

namespace relume::ui {

// Only tasks (the worker thread) read or write this.
struct StudioSession::WorkerState {
    std::shared_ptr<const relume::DataSet> data;
    // Encoder sessions over `data`, each keeping the PCA of its last encode: `main` follows the
    // user's encodes (and rate control's trials), and serves the sweep points that share its PCA
    // (the quality axis under rd, R_B and R_A under paper); `side` serves the other sweep points
    // (the k axis).
    std::unique_ptr<relume::EncoderSession> main, side;
    QString mainKey; // pcaKey() of the settings `main` last encoded

    void setData(std::shared_ptr<const relume::DataSet> d) {
        main.reset(); // the sessions refer to the old data set: before it goes
        side.reset();
        mainKey.clear();
        data = std::move(d);
    }
    relume::EncoderSession& foreground(const relume::EncodeSettings& s) {
        if (!main)
            main = std::make_unique<relume::EncoderSession>(*data);
        mainKey = pcaKey(s);
        return *main;
    }
    relume::EncoderSession& forSweep(const relume::EncodeSettings& s) {
        if (main && mainKey == pcaKey(s))
            return *main;
        if (!side)
            side = std::make_unique<relume::EncoderSession>(*data);
        return *side;
    }
};

namespace {
const QString kTagOpen = QStringLiteral("open");
const QString kTagEncode = QStringLiteral("encode");
const QString kTagRelight = QStringLiteral("relight");
const QString kTagOriginal = QStringLiteral("original");
const QString kTagReference = QStringLiteral("reference");
const QString kTagSweep = QStringLiteral("sweep");

bool isForeground(const QString& tag) {
    return tag != kTagSweep && tag != kTagRelight;
}

double secondsSince(const QElapsedTimer& t) {
    return double(t.nsecsElapsed()) * 1e-9;
}

bool looksLikeBundle(const QString& path) {
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly))
        return path.endsWith(QLatin1String(".relume"));
    const QByteArray head = f.read(8);
    return head.size() == 8 && std::memcmp(head.constData(), relume::bundle::kMagic, 8) == 0;
}
} // namespace

StudioSession::StudioSession(QObject* parent)
    : QObject(parent), state_(std::make_shared<WorkerState>()),
      runner_(std::make_unique<TaskRunner>()), relightRunner_(std::make_unique<TaskRunner>()) {
    qRegisterMetaType<SnapshotPtr>();
    qRegisterMetaType<EigenReferencePtr>();
    qRegisterMetaType<DataInfo>();
    qRegisterMetaType<SweepPoint>();
    qRegisterMetaType<HistoryEntry>();
    connect(runner_.get(), &TaskRunner::progressed, this,
            [this](const QString& tag, const QString& stage, double f) {
                if (isForeground(tag))
                    emit progressed(stage, f);
            });
    connect(runner_.get(), &TaskRunner::started, this, [this](const QString& tag) {
        if (isForeground(tag)) {
            ++foregroundRunning_;
            emit progressed(tag, 0.0); // until the job reports its first stage
        }
        updateBusy();
    });
    connect(runner_.get(), &TaskRunner::finished, this, &StudioSession::onTaskFinished);
    connect(runner_.get(), &TaskRunner::idle, this, &StudioSession::scheduleSweep);
}

StudioSession::~StudioSession() {
    // Join the workers before anything they could deliver to goes away.
    relightRunner_.reset();
    runner_.reset();
}

template <class F> void StudioSession::w_deliver(int generation, F&& fn) {
    QPointer<StudioSession> guard(this);
    QMetaObject::invokeMethod(
        this,
        [guard, generation, fn = std::forward<F>(fn)]() mutable {
            if (guard && guard->generation_ == generation)
                fn();
        },
        Qt::QueuedConnection);
}

// What was open stays (info, snapshot, the worker's data set) until the new source has loaded,
// so that a source that fails to open leaves the session as it was (abandonOpen).
void StudioSession::beginOpen(const QString& source) {
    ++generation_;
    runner_->cancelAll();
    runner_->cancelTag(kTagSweep);
    if (!loading_) {
        openBeforeLoading_ = open_;
        encodeBeforeLoading_ = encodePending_;
    }
    open_ = false;
    loading_ = true;
    sweepQueued_ = false;
    encodePending_ = false;
    emit opening(source);
    updateBusy();
}

void StudioSession::abandonOpen() {
    if (!loading_)
        return;
    loading_ = false;
    open_ = openBeforeLoading_;
    // The open stopped the previous data set's encode: ask for it again.
    if (open_ && encodeBeforeLoading_)
        requestEncode(requested_, goal_);
    updateBusy();
}

void StudioSession::finishOpen(const DataInfo& info, const SnapshotPtr& bundleSnapshot) {
    info_ = info;
    open_ = true;
    loading_ = false;
    current_.reset();
    reference_.reset();
    known_.clear();
    emit opened(info_);
    if (bundleSnapshot) {
        current_ = bundleSnapshot;
        requested_.k = bundleSnapshot->settings.k;
        emit encoded(current_);
    } else if (info_.hasImages) {
        requested_.k = std::clamp(requested_.k, 1, maxK());
        requestEncode(requested_, goal_);
    }
    updateBusy();
}

void StudioSession::openPath(const QString& path) {
    beginOpen(path);
    const int gen = generation_;
    auto state = state_;
    runner_->post(kTagOpen, [this, gen, state, path](TaskContext& ctx) {
        QElapsedTimer t;
        t.start();
        auto fail = [this, gen](const relume::Status& status) {
            const bool cancelled = status.code() == relume::ErrorCode::Cancelled;
            const QString msg = QString::fromStdString(status.message());
            w_deliver(gen, [this, msg, cancelled] {
                abandonOpen();
                if (!cancelled)
                    emit failed(tr("Opening"), msg);
            });
        };
        if (isTiledBundlePath(path)) { // the overview only: tiles follow the view
            ctx.progress("read bundle", 0.0);
            DataInfo info;
            auto snap = buildTiledSnapshot(path, 0, info);
            ctx.progress("read bundle", 1.0);
            if (!snap) {
                fail(snap.status());
                return;
            }
            state->setData(nullptr);
            w_deliver(gen, [this, info, s = snap.value()] { finishOpen(info, s); });
            return;
        }
        if (looksLikeBundle(path)) {
            ctx.progress("read bundle", 0.0);
            auto bytes = relume::readFile(path.toStdString());
            if (!bytes) {
                fail(bytes.status());
                return;
            }
            DataInfo info;
            auto snap = buildBundleSnapshot(path, std::move(bytes.value()), 0, info);
            ctx.progress("read bundle", 1.0);
            if (!snap) {
                fail(snap.status());
                return;
            }
            state->setData(nullptr); // a bundle has no source images
            w_deliver(gen, [this, info, s = snap.value()] { finishOpen(info, s); });
            return;
        }
        auto data = relume::loadDataSet(path.toStdString(), {}, ctx.progressFn());
        if (!data) {
            fail(data.status());
            return;
        }
        auto shared = std::make_shared<const relume::DataSet>(std::move(data.value()));
        state->setData(shared);
        const DataInfo info = describeDataSet(*shared, path, secondsSince(t));
        w_deliver(gen, [this, info] { finishOpen(info, nullptr); });
    });
}

void StudioSession::openSample(int width, int height, int thetas, int phis) {
    beginOpen(QStringLiteral("sample"));
    const int gen = generation_;
    auto state = state_;
    runner_->post(kTagOpen, [this, gen, state, width, height, thetas, phis](TaskContext& ctx) {
        QElapsedTimer t;
        t.start();
        ctx.progress("render sample", 0.0);
        relume::SampleSceneOptions opt;
        opt.width = width;
        opt.height = height;
        opt.thetaCount = thetas;
        opt.phiCount = phis;
        auto shared = std::make_shared<const relume::DataSet>(relume::makeSampleDataSet(opt));
        ctx.progress("render sample", 1.0);
        state->setData(shared);
        DataInfo info = describeDataSet(*shared, QStringLiteral("sample"), secondsSince(t));
        info.title =
            tr("Sample scene %1x%2, %3x%4 lights").arg(width).arg(height).arg(thetas).arg(phis);
        w_deliver(gen, [this, info] { finishOpen(info, nullptr); });
    });
}

void StudioSession::openDataSet(std::shared_ptr<const relume::DataSet> data, const QString& title) {
    beginOpen(title);
    const int gen = generation_;
    auto state = state_;
    runner_->post(kTagOpen, [this, gen, state, data, title](TaskContext&) {
        state->setData(data);
        DataInfo info = describeDataSet(*data, title, 0.0);
        info.title = title;
        w_deliver(gen, [this, info] { finishOpen(info, nullptr); });
    });
}

int StudioSession::maxK() const {
    if (current_ && current_->fromBundle)
        return current_->settings.k;
    return std::max(1, std::min(info_.count, 64));
}

void StudioSession::requestEncode(const relume::EncodeSettings& settings, const RateGoal& goal) {
    requested_ = settings;
    goal_ = goal;
    if (!open_ || !info_.hasImages)
        return;
    sweepsPaused_ = false;
    const int serial = ++serial_;
    const int gen = generation_;
    encodePending_ = true;
    emit encodeStarted(settings);
    auto state = state_;
    runner_->post(kTagEncode, [this, gen, state, settings, goal, serial](TaskContext& ctx) {
        if (!state->data)
            return;
        QElapsedTimer t;
        t.start();
        relume::EncoderSession& encoder = state->foreground(settings);
        relume::EncodeSettings used = settings;
        RateControlInfo rc;
        relume::Result<relume::EncodeResult> result =
            relume::Status::error(relume::ErrorCode::Internal, "not encoded");
        if (goal.manual()) {
            result = encoder.encode(settings, ctx.progressFn());
        } else {
            const relume::RateTarget target{goal.mode == RateMode::TargetPsnr
                                                ? relume::RateTarget::Kind::Psnr
                                                : relume::RateTarget::Kind::Size,
                                            goal.target()};
            auto searched = relume::encodeToTarget(
                encoder, settings, target,
                [&ctx](std::string_view, double f) { return ctx.progress("rate control", f); });
            if (!searched) {
                result = searched.status();
            } else {
                rc.used = true;
                rc.mode = goal.mode;
                rc.target = target.value;
                rc.trials = int(searched->trials.size());
                rc.reached = searched->reached;
                rc.note = QString::fromStdString(searched->note);
                used = searched->settings;
                result = std::move(searched->result);
            }
        }
        const double seconds = secondsSince(t);
        if (!result) {
            const bool cancelled = result.status().code() == relume::ErrorCode::Cancelled;
            const QString msg = QString::fromStdString(result.status().message());
            w_deliver(gen, [this, msg, cancelled, serial] {
                if (serial == serial_)
                    encodePending_ = false;
                if (!cancelled)
                    emit failed(tr("Encoding"), msg);
                updateBusy();
            });
            return;
        }
        auto snap = buildSnapshot(std::move(result.value()), used, serial, seconds, rc);
        w_deliver(gen, [this, snap] { onEncoded(snap); });
    });
    updateBusy();
}

void StudioSession::onEncoded(const SnapshotPtr& snap) {
    current_ = snap;
    if (snap->serial == serial_) {
        encodePending_ = false;
        // Rate control chose the rates: the sweeps and the next request start from them.
        if (snap->rateControl.used)
            requested_ = snap->settings;
    }
    const HistoryEntry entry = historyEntryOf(*snap);
    const QString key = settingsKey(snap->settings);
    emit encoded(snap);
    emit historyAdded(entry);
    if (snap->evaluated() && !known_.contains(key)) {
        known_.insert(key);
        SweepPoint p;
        p.settings = snap->settings;
        p.value = snap->settings.k;
        p.psnr = entry.psnr;
        p.bytes = entry.bytes;
        p.ratio = entry.ratio;
        p.encodeSeconds = entry.encodeSeconds;
        p.pcaReused = snap->stats().pcaReused;
        emit sweepPointReady(p);
    }
    updateBusy();
}

void StudioSession::requestRelight(RelightRequest request) {
    if (!request.snapshot || !request.snapshot->engine)
        return;
    const int gen = generation_;
    relightRunner_->post(kTagRelight, [this, gen, request](TaskContext& ctx) {
        QElapsedTimer t;
        t.start();
        const auto& engine = *request.snapshot->engine;
        const auto combination = engine.combine(request.lights);
        if (ctx.cancelled())
            return;
        const relume::ImageF lit = engine.render(combination, 0);
        const double seconds = secondsSince(t);
        if (ctx.cancelled())
            return;
        QImage img = composePreview(lit, request.compose);
        w_deliver(gen, [this, id = request.id, img, seconds] { emit relit(id, img, seconds); });
    });
}

void StudioSession::requestOriginal(int sample) {
    if (!info_.hasImages)
        return;
    const int gen = generation_;
    auto state = state_;
    runner_->post(
        kTagOriginal,
        [this, gen, state, sample](TaskContext&) {
            if (!state->data)
                return;
            QImage img = originalImage(*state->data, sample);
            w_deliver(gen, [this, sample, img] { emit originalReady(sample, img); });
        },
        TaskPriority::Interactive);
}

void StudioSession::requestEigenReference() {
    if (!current_ || !info_.hasImages)
        return;
    const relume::EncodeSettings s = current_->settings;
    if (reference_ && reference_->key == pcaKey(s)) {
        emit eigenReferenceReady(reference_);
        return;
    }
    const int gen = generation_;
    auto state = state_;
    runner_->post(
        kTagReference,
        [this, gen, state, s](TaskContext& ctx) {
            if (!state->data)
                return;
            auto ref = computeEigenReference(*state->data, s, ctx.progressFn());
            if (!ref) {
                const bool cancelled = ref.status().code() == relume::ErrorCode::Cancelled;
                const QString msg = QString::fromStdString(ref.status().message());
                w_deliver(gen, [this, msg, cancelled] {
                    if (!cancelled)
                        emit failed(tr("Eigenimage reference"), msg);
                });
                return;
            }
            auto shared = std::make_shared<const EigenReference>(std::move(ref.value()));
            w_deliver(gen, [this, shared] {
                reference_ = shared;
                emit eigenReferenceReady(shared);
            });
        },
        TaskPriority::Interactive);
}

void StudioSession::cancel() {
    runner_->cancelAll();
    runner_->cancelTag(kTagSweep);
    sweepQueued_ = false;
    sweepsPaused_ = true;
    encodeBeforeLoading_ = false;
    abandonOpen(); // a cancelled open leaves what was open before
    encodePending_ = false;
    updateBusy();
}

void StudioSession::setSweepsEnabled(bool enabled) {
    sweepsEnabled_ = enabled;
    if (!enabled)
        runner_->cancelTag(kTagSweep);
    else
        scheduleSweep();
}

bool StudioSession::sweepsComplete() const {
    if (!open_ || !info_.hasImages)
        return true;
    return !nextSweepPoint(requested_, maxK(),
                           [this](const QString& key) { return known_.contains(key); });
}

void StudioSession::onTaskFinished(const QString& tag, bool cancelled) {
    if (isForeground(tag))
        foregroundRunning_ = std::max(0, foregroundRunning_ - 1);
    if (tag == kTagSweep && cancelled)
        sweepQueued_ = false;
    updateBusy();
}

void StudioSession::scheduleSweep() {
    if (!sweepsEnabled_ || sweepsPaused_ || sweepQueued_ || !open_ || !info_.hasImages ||
        encodePending_ || !current_)
        return;
    auto isKnown = [this](const QString& key) { return known_.contains(key); };
    const auto next = nextSweepPoint(requested_, maxK(), isKnown);
    int total = 0, done = 0;
    for (const SweepAxis axis : sweepAxes(requested_))
        for (double v : sweepValues(requested_, axis, maxK())) {
            ++total;
            done += isKnown(settingsKey(withAxisValue(requested_, axis, v))) ? 1 : 0;
        }
    emit sweepProgress(done, total);
    if (!next)
        return;
    sweepQueued_ = true;
    const int gen = generation_;
    auto state = state_;
    const PlannedPoint plan = *next;
    runner_->post(
        kTagSweep,
        [this, gen, state, plan](TaskContext& ctx) {
            if (!state->data)
                return;
            QElapsedTimer t;
            t.start();
            auto r = state->forSweep(plan.settings).encode(plan.settings, ctx.progressFn());
            const double seconds = secondsSince(t);
            if (!r) {
                const bool cancelled = r.status().code() == relume::ErrorCode::Cancelled;
                w_deliver(gen, [this, key = settingsKey(plan.settings), cancelled] {
                    sweepQueued_ = false;
                    if (!cancelled)
                        known_.insert(key); // an invalid point: do not retry it forever
                });
                return;
            }
            SweepPoint p;
            p.axis = plan.axis;
            p.value = plan.value;
            p.settings = plan.settings;
            p.psnr = r->stats.evaluated ? r->stats.metrics.psnr : 0.0;
            p.bytes = r->stats.bundleBytes;
            p.ratio = r->stats.ratio;
            p.encodeSeconds = seconds;
            p.pcaReused = r->stats.pcaReused;
            w_deliver(gen, [this, p] {
                sweepQueued_ = false;
                known_.insert(settingsKey(p.settings));
                emit sweepPointReady(p);
            });
        },
        TaskPriority::Background);
}

void StudioSession::updateBusy() {
    const bool busy = loading_ || encodePending_ || foregroundRunning_ > 0;
    if (busy != busy_) {
        busy_ = busy;
        emit busyChanged(busy_);
    }
}

} // namespace relume::ui
