// The GUI thread's handle on the codec. It owns the worker (TaskRunner); the data set and the
// encoder's results live in a worker-side state that only tasks touch. Results come back as
// immutable snapshots through queued calls guarded by a QPointer, and are re-emitted as signals.
#pragma once

#include "render/preview_compose.h"
#include "session/session_types.h"
#include "session/task_runner.h"

#include "relume/encoder.h"
#include "relume/relight.h"

#include <QImage>
#include <QObject>
#include <QSet>

#include <memory>
#include <vector>

namespace relume {
struct DataSet;
}

namespace relume::ui {

struct RelightRequest {
    quint64 id = 0;
    SnapshotPtr snapshot;
    std::vector<relume::Light> lights;
    ComposeParams compose;
};

class StudioSession : public QObject {
    Q_OBJECT
public:
    explicit StudioSession(QObject* parent = nullptr);
    ~StudioSession() override;

    // Opening: each replaces what was open. A data set is encoded at once with the requested
    // settings; a bundle is decoded and becomes the current snapshot.
    void openPath(const QString& path); // .lp, a folder holding one, or a .relume bundle
    void openSample(int width, int height, int thetas, int phis);
    void openDataSet(std::shared_ptr<const relume::DataSet> data, const QString& title);

    // Coalesced: the latest request wins. A target goal runs rate control
    // (relume::encodeToTarget) from these settings; the snapshot then holds the settings it chose.
    // Encodes reuse the PCA of the previous one when block, colour, k and solver are unchanged.
    void requestEncode(const relume::EncodeSettings& settings, const RateGoal& goal = {});
    void requestRelight(RelightRequest request);
    void requestOriginal(int sample);
    void requestEigenReference();
    // The Cancel button: stops the running job, drops queued ones, pauses the sweeps until
    // the next encode request.
    void cancel();

    const DataInfo& info() const { return info_; }
    SnapshotPtr current() const { return current_; }
    const relume::EncodeSettings& requestedSettings() const { return requested_; }
    void setRequestedSettings(const relume::EncodeSettings& s) { requested_ = s; }
    const RateGoal& requestedGoal() const { return goal_; }
    void setRequestedGoal(const RateGoal& g) { goal_ = g; }
    bool isOpen() const { return open_; }
    bool loading() const { return loading_; }
    // An encode was asked for and its result has not arrived yet.
    bool encodePending() const { return encodePending_; }
    void setSweepsEnabled(bool enabled);
    bool sweepsEnabled() const { return sweepsEnabled_; }
    // True once every sweep point for the current settings is known.
    bool sweepsComplete() const;
    int maxK() const;
    TaskRunner& runner() { return *runner_; }
    // Relighting has its own worker (it reads only the immutable snapshot): a light drag never
    // waits for, nor stops, an encode or a background sweep.
    TaskRunner& relightRunner() { return *relightRunner_; }

signals:
    void opening(const QString& source);
    void opened(const relume::ui::DataInfo& info);
    void encodeStarted(const relume::EncodeSettings& settings);
    void encoded(const relume::ui::SnapshotPtr& snapshot);
    void relit(quint64 id, const QImage& image, double seconds);
    void originalReady(int sample, const QImage& image);
    void eigenReferenceReady(const relume::ui::EigenReferencePtr& reference);
    void sweepPointReady(const relume::ui::SweepPoint& point);
    void historyAdded(const relume::ui::HistoryEntry& entry);
    void failed(const QString& what, const QString& message);
    // Foreground jobs only (open, encode, reference); fraction 1 when done.
    void progressed(const QString& stage, double fraction);
    void busyChanged(bool busy);
    void sweepProgress(int done, int total);

private:
    struct WorkerState;
    template <class F> void w_deliver(int generation, F&& fn);
    void beginOpen(const QString& source);
    void finishOpen(const DataInfo& info, const SnapshotPtr& bundleSnapshot);
    // An open that failed or was cancelled: what was open before stays open.
    void abandonOpen();
    void onEncoded(const SnapshotPtr& snap);
    void onTaskFinished(const QString& tag, bool cancelled);
    void scheduleSweep();
    void updateBusy();

    DataInfo info_;
    SnapshotPtr current_;
    relume::EncodeSettings requested_;
    RateGoal goal_;
    int generation_ = 0;
    int serial_ = 0;
    bool open_ = false;
    bool openBeforeLoading_ = false;   // restored when an open fails
    bool encodeBeforeLoading_ = false; // and its encode asked for again
    bool loading_ = false;
    bool encodePending_ = false;
    bool sweepsEnabled_ = true;
    bool sweepsPaused_ = false;
    bool sweepQueued_ = false;
    bool busy_ = false;
    int foregroundRunning_ = 0;
    QSet<QString> known_; // settings keys with a known PSNR (sweeps and user encodes)
    EigenReferencePtr reference_;
    std::shared_ptr<WorkerState> state_; // touched by tasks only
    // Last: destroyed (joined) first (the destructor joins them explicitly, relighting first).
    std::unique_ptr<TaskRunner> runner_;
    std::unique_ptr<TaskRunner> relightRunner_;
};

} // namespace relume::ui
