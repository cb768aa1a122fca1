// A worker thread of the studio. Requests are tagged: a newer request with the same tag
// replaces a queued one and asks a running one to stop, so while a slider or a light is being
// dragged only the latest request is worked on. Foreground tasks run first, then interactive
// ones, then background ones; a foreground request stops a running background task (the sweeps
// that feed the plots), an interactive one (a captured image, the eigenimage reference) waits
// for it instead, so that looking at things does not restart the sweeps.
//
// Thread prefixes: w_ functions run on the worker thread, everything else on the GUI thread.
#pragma once

#include "relume/progress.h"

#include <QObject>
#include <QString>

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string_view>

class QThread;

namespace relume::ui {

enum class TaskPriority { Foreground, Background, Interactive };

class TaskRunner;

// Handed to a running task: whether it should stop, and a progress sink.
class TaskContext {
public:
    // True once the task was superseded, cancelled or the runner is stopping.
    bool cancelled() const { return cancel_->load(); }
    // Reports progress (throttled); returns false when the task should stop.
    bool progress(std::string_view stage, double fraction);
    // The core's progress contract bound to this task.
    relume::ProgressFn progressFn();
    const QString& tag() const { return tag_; }

private:
    friend class TaskRunner;
    TaskContext(TaskRunner* runner, QString tag, std::shared_ptr<std::atomic<bool>> cancel)
        : runner_(runner), tag_(std::move(tag)), cancel_(std::move(cancel)) {}
    TaskRunner* runner_;
    QString tag_;
    std::shared_ptr<std::atomic<bool>> cancel_;
    qint64 lastReportMs_ = -1000;
    std::string lastStage_;
};

class TaskRunner : public QObject {
    Q_OBJECT
public:
    using Task = std::function<void(TaskContext&)>;

    explicit TaskRunner(QObject* parent = nullptr);
    ~TaskRunner() override; // cancels everything and joins the thread

    // Queues a task (see the header comment for the replacement rules).
    void post(const QString& tag, Task task, TaskPriority priority = TaskPriority::Foreground);
    // Drops queued tasks with this tag and asks a running one to stop.
    void cancelTag(const QString& tag);
    // Drops every queued foreground task and stops the running task (the Cancel button).
    void cancelAll();
    // Queued plus running tasks.
    int pending() const;
    bool isWorkerThread() const;

signals:
    // All emitted from the worker thread; connect with the default (queued) connection.
    void started(const QString& tag);
    void progressed(const QString& tag, const QString& stage, double fraction);
    void finished(const QString& tag, bool cancelled);
    // The queue became empty and nothing runs.
    void idle();

private:
    struct Item {
        QString tag;
        Task task;
        TaskPriority priority;
        std::shared_ptr<std::atomic<bool>> cancel;
    };
    friend class TaskContext;

    struct Running {
        QString tag;
        TaskPriority priority = TaskPriority::Foreground;
        std::shared_ptr<std::atomic<bool>> cancel;
    };

    void w_loop();
    bool takeNext(Item& out); // blocks; false when stopping

    mutable std::mutex mutex_;
    std::condition_variable wake_;
    std::deque<Item> queue_;
    Running running_;
    bool hasRunning_ = false;
    bool stopping_ = false;
    QThread* thread_ = nullptr;
};

} // namespace relume::ui
