#include "session/task_runner.h"

#include <QDateTime>
#include <QThread>

#include <algorithm>

namespace relume::ui {

bool TaskContext::progress(std::string_view stage, double fraction) {
    if (cancelled())
        return false;
    // Throttle to ~20 reports a second; always report a new stage and the end.
    const qint64 now = QDateTime::currentMSecsSinceEpoch();
    if (stage != lastStage_ || fraction >= 1.0 || now - lastReportMs_ >= 50) {
        lastReportMs_ = now;
        lastStage_ = std::string(stage);
        emit runner_->progressed(tag_, QString::fromUtf8(stage.data(), qsizetype(stage.size())),
                                 fraction);
    }
    return !cancelled();
}

relume::ProgressFn TaskContext::progressFn() {
    return [this](std::string_view stage, double fraction) { return progress(stage, fraction); };
}

TaskRunner::TaskRunner(QObject* parent) : QObject(parent) {
    thread_ = QThread::create([this] { w_loop(); });
    thread_->setObjectName(QStringLiteral("relume-worker"));
    thread_->start();
}

TaskRunner::~TaskRunner() {
    {
        std::lock_guard lock(mutex_);
        stopping_ = true;
        for (auto& item : queue_)
            item.cancel->store(true);
        queue_.clear();
        if (hasRunning_)
            running_.cancel->store(true);
    }
    wake_.notify_all();
    thread_->wait();
    delete thread_;
}

void TaskRunner::post(const QString& tag, Task task, TaskPriority priority) {
    {
        std::lock_guard lock(mutex_);
        if (stopping_)
            return;
        Item item{tag, std::move(task), priority, std::make_shared<std::atomic<bool>>(false)};
        bool replaced = false;
        for (auto& queued : queue_) {
            if (queued.tag == tag) {
                queued = std::move(item); // keeps its place in the queue, latest wins
                replaced = true;
                break;
            }
        }
        if (hasRunning_ && (running_.tag == tag || (priority == TaskPriority::Foreground &&
                                                    running_.priority == TaskPriority::Background)))
            running_.cancel->store(true);
        if (!replaced)
            queue_.push_back(std::move(item));
    }
    wake_.notify_all();
}

void TaskRunner::cancelTag(const QString& tag) {
    std::lock_guard lock(mutex_);
    std::erase_if(queue_, [&](const Item& i) { return i.tag == tag; });
    if (hasRunning_ && running_.tag == tag)
        running_.cancel->store(true);
}

void TaskRunner::cancelAll() {
    std::lock_guard lock(mutex_);
    std::erase_if(queue_, [](const Item& i) { return i.priority != TaskPriority::Background; });
    if (hasRunning_)
        running_.cancel->store(true);
}

int TaskRunner::pending() const {
    std::lock_guard lock(mutex_);
    return int(queue_.size()) + (hasRunning_ ? 1 : 0);
}

bool TaskRunner::isWorkerThread() const {
    return QThread::currentThread() == thread_;
}

bool TaskRunner::takeNext(Item& out) {
    std::unique_lock lock(mutex_);
    wake_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
    if (stopping_)
        return false;
    auto it = std::find_if(queue_.begin(), queue_.end(),
                           [](const Item& i) { return i.priority == TaskPriority::Foreground; });
    if (it == queue_.end())
        it = std::find_if(queue_.begin(), queue_.end(),
                          [](const Item& i) { return i.priority == TaskPriority::Interactive; });
    if (it == queue_.end())
        it = queue_.begin();
    out = std::move(*it);
    queue_.erase(it);
    running_ = Running{out.tag, out.priority, out.cancel};
    hasRunning_ = true;
    return true;
}

void TaskRunner::w_loop() {
    Item item;
    while (takeNext(item)) {
        emit started(item.tag);
        TaskContext ctx(this, item.tag, item.cancel);
        item.task(ctx);
        const bool wasCancelled = item.cancel->load();
        bool nowIdle = false;
        {
            std::lock_guard lock(mutex_);
            hasRunning_ = false;
            running_ = Running{};
            nowIdle = queue_.empty() && !stopping_;
        }
        emit finished(item.tag, wasCancelled);
        item = Item{};
        if (nowIdle)
            emit idle();
    }
}

} // namespace relume::ui
