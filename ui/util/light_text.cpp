#include "util/light_text.h"

#include <QColor>
#include <QStringList>

#include <cmath>

namespace relume::ui {

bool parseLightColour(const QString& input, Eigen::Vector3d& out, QString& error) {
    const QString text = input.trimmed();
    if (text.startsWith(QLatin1Char('#'))) {
        const QColor c = QColor::fromString(text);
        if (!c.isValid() || text.size() != 7) {
            error = QStringLiteral("colour '%1' is not #rrggbb").arg(text);
            return false;
        }
        out = Eigen::Vector3d(c.red(), c.green(), c.blue()) / 255.0;
        return true;
    }
    QString body = text;
    double scale = 1.0;
    if (body.endsWith(QLatin1String("/255"))) {
        body.chop(4);
        scale = 255.0;
    }
    const QStringList parts = body.split(QLatin1Char(','));
    if (parts.size() != 3) {
        error = QStringLiteral("colour '%1' is not R,G,B (0–1), R,G,B/255 or #rrggbb").arg(text);
        return false;
    }
    Eigen::Vector3d c;
    for (int i = 0; i < 3; ++i) {
        bool ok = false;
        c[i] = parts[i].trimmed().toDouble(&ok);
        if (!ok || !std::isfinite(c[i]) || c[i] < 0) {
            error = QStringLiteral("colour '%1': '%2' is not a number of 0 or more")
                        .arg(text, parts[i].trimmed());
            return false;
        }
        if (c[i] > scale) {
            error = scale == 1.0
                        ? QStringLiteral("colour '%1' is outside 0–1: write 0–1 values, or 8-bit "
                                         "ones as %1/255, or #rrggbb")
                              .arg(text)
                        : QStringLiteral("colour '%1' is outside 0–255").arg(text);
            return false;
        }
    }
    out = c / scale;
    return true;
}

bool parseStudioLight(const QString& input, relume::Light& out, QString& error) {
    const QString text = input.trimmed();
    QStringList parts = text.split(QLatin1Char(','));
    QString colour;
    if (!parts.isEmpty() && parts.last().trimmed().startsWith(QLatin1Char('#'))) {
        colour = parts.takeLast();
    } else if (parts.size() == 7) {
        colour = parts.mid(4).join(QLatin1Char(','));
        parts = parts.mid(0, 4);
    }
    if (parts.size() != 3 && parts.size() != 4) {
        error = QStringLiteral("a light is X,Y,Z[,INTENSITY[,R,G,B | R,G,B/255 | #rrggbb]]; got "
                               "'%1'")
                    .arg(text);
        return false;
    }
    relume::Light l;
    std::string e;
    if (!relume::parseLight(parts.join(QLatin1Char(',')).toStdString(), l, e)) {
        error = QString::fromStdString(e);
        return false;
    }
    if (!colour.isEmpty() && !parseLightColour(colour, l.color, error)) {
        error = QStringLiteral("light '%1': %2").arg(text, error);
        return false;
    }
    out = l;
    return true;
}

} // namespace relume::ui
