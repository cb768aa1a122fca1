#include "panels/preview/cpu_preview.h"

#include "session/studio_session.h"
#include "session/tiled_snapshot.h"

#include "relume/metrics.h"

#include <QPainter>

#include <algorithm>

namespace relume::ui {

CpuPreview::CpuPreview(StudioSession* session, QWidget* parent)
    : QWidget(parent), session_(session) {
    alive_->object = this;
    setAttribute(Qt::WA_OpaquePaintEvent);
    connect(session_, &StudioSession::relit, this,
            [this](quint64 id, const QImage& image, double seconds) {
                if (id != requestedId_)
                    return; // an older frame: a newer one is on its way
                frame_ = image;
                shownId_ = id;
                frameMode_ = state_.mode;
                differenceGain_ =
                    state_.mode == PreviewMode::Difference
                        ? image.text(QString::fromLatin1(kDifferenceGainKey)).toDouble()
                        : 0.0;
                frameSeconds_ = seconds;
                update();
                emit frameReady();
            });
}

CpuPreview::~CpuPreview() {
    std::lock_guard lock(alive_->mutex);
    alive_->object = nullptr;
}

void CpuPreview::setState(const PreviewState& s) {
    state_ = s;
    if (!s.snapshot) {
        frame_ = QImage();
        shownId_ = requestedId_;
        updateTilePlan();
        update();
        return;
    }
    RelightRequest r;
    r.id = ++requestedId_;
    updateTilePlan(); // the visible tiles relit for this state too
    r.snapshot = s.snapshot;
    r.lights = s.lights;
    r.compose.exposureEv = s.exposureEv;
    r.compose.whiteBalance = s.whiteBalance;
    r.compose.transfer =
        relume::displayTransfer(s.snapshot->model->sourceFormat, s.snapshot->model->transfer);
    r.compose.mode = s.mode;
    r.compose.original = s.original;
    r.compose.originalScale = s.originalScale;
    r.compose.normals = s.normals;
    r.compose.lights = s.lights;
    r.compose.specular = s.specular;
    r.compose.split = s.split;
    session_->requestRelight(std::move(r));
}

void CpuPreview::setView(const PreviewView& view) {
    state_.view = view;
    updateTilePlan();
    update();
}

QSize CpuPreview::imageSize() const {
    if (state_.snapshot && state_.snapshot->model)
        return previewImageSize(*state_.snapshot);
    return frame_.size();
}

void CpuPreview::paintEvent(QPaintEvent*) {
    QPainter p(this);
    p.fillRect(rect(), QColor(41, 41, 43));
    if (frame_.isNull())
        return;
    // The composed frame holds both images when side by side (the relit one, a gap, the
    // captured one): each is drawn where the shared geometry puts it.
    const QSize image = imageSize();
    const bool two = frameMode_ == PreviewMode::SideBySide && frame_.width() > image.width();
    const auto rects = previewRects(
        size(), image, two ? PreviewMode::SideBySide : PreviewMode::Relit, two, state_.view);
    if (rects.empty())
        return;
    p.setRenderHint(QPainter::SmoothPixmapTransform, rects[0].width() < image.width());
    p.drawImage(rects[0], frame_,
                QRectF(0, 0, std::min(image.width(), frame_.width()),
                       std::min(image.height(), frame_.height())));
    if (two && rects.size() > 1)
        p.drawImage(rects[1], frame_,
                    QRectF(image.width() + kSideBySideGap, 0,
                           frame_.width() - image.width() - kSideBySideGap, frame_.height()));
    paintTiles(p);
}

} // namespace relume::ui
