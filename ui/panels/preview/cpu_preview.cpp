#include "panels/preview/cpu_preview.h"

#include "session/studio_session.h"

#include "relume/metrics.h"

#include <QPainter>

namespace relume::ui {

CpuPreview::CpuPreview(StudioSession* session, QWidget* parent)
    : QWidget(parent), session_(session) {
    setAttribute(Qt::WA_OpaquePaintEvent);
    connect(session_, &StudioSession::relit, this,
            [this](quint64 id, const QImage& image, double seconds) {
                if (id != requestedId_)
                    return; // an older frame: a newer one is on its way
                frame_ = image;
                shownId_ = id;
                frameSeconds_ = seconds;
                update();
                emit frameReady();
            });
}

void CpuPreview::setState(const PreviewState& s) {
    state_ = s;
    if (!s.snapshot) {
        frame_ = QImage();
        shownId_ = requestedId_;
        update();
        return;
    }
    RelightRequest r;
    r.id = ++requestedId_;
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
    session_->requestRelight(std::move(r));
}

void CpuPreview::paintEvent(QPaintEvent*) {
    QPainter p(this);
    p.fillRect(rect(), QColor(41, 41, 43));
    if (frame_.isNull())
        return;
    // The composed frame already holds both images when side by side: fit it as one.
    const auto rects = previewRects(size(), frame_.size(), PreviewMode::Relit, false);
    if (rects.empty())
        return;
    p.setRenderHint(QPainter::SmoothPixmapTransform, rects[0].width() < frame_.width());
    p.drawImage(rects[0], frame_);
}

} // namespace relume::ui
