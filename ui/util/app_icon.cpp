#include "util/app_icon.h"

#include <QPainter>
#include <QPainterPath>
#include <QPixmap>

namespace relume::ui {

static QPixmap paintIcon(int size) {
    QPixmap pm(size, size);
    pm.fill(Qt::transparent);
    QPainter p(&pm);
    p.setRenderHint(QPainter::Antialiasing);
    p.scale(size / 128.0, size / 128.0);
    p.setPen(Qt::NoPen);
    p.setBrush(QColor(0x23, 0x26, 0x2d));
    p.drawRoundedRect(QRectF(4, 4, 120, 120), 22, 22);
    p.setBrush(QColor(0x3a, 0x3f, 0x4a));
    for (auto [x, y] : {std::pair{16, 80}, {48, 80}, {80, 80}, {32, 96}, {64, 96}, {96, 96}})
        p.drawRect(x, y, 16, 16);
    QRadialGradient g(QPointF(51, 40), 51);
    g.setColorAt(0, QColor(0xff, 0xe9, 0xa8));
    g.setColorAt(0.45, QColor(0xf3, 0xa5, 0x3c));
    g.setColorAt(1, QColor(0x7a, 0x2e, 0x0e));
    p.setBrush(g);
    p.drawEllipse(QPointF(64, 62), 34, 34);
    p.setPen(QPen(QColor(0xff, 0xe9, 0xa8), 5, Qt::SolidLine, Qt::RoundCap));
    p.drawLine(98, 18, 108, 8);
    p.drawLine(104, 32, 118, 28);
    p.drawLine(86, 12, 88, 2);
    return pm;
}

QIcon appIcon() {
    static const QIcon icon = [] {
        QIcon i;
        for (int s : {16, 24, 32, 48, 64, 128, 256})
            i.addPixmap(paintIcon(s));
        return i;
    }();
    return icon;
}

} // namespace relume::ui
