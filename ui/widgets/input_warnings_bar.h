// The input's warnings after an import (DataSet::warnings: light vectors normalised, image paths
// found beside the light file, an ICC profile that is not converted, ...) as a banner over the
// studio's panels: the count and the first warning, "Show all" for the list, "Dismiss". Hidden
// while the open data set has none (and for a bundle).
#pragma once

#include <QString>
#include <QStringList>
#include <QWidget>

class QLabel;
class QListWidget;
class QMainWindow;
class QPushButton;

namespace relume::ui {

struct DataInfo;
class StudioSession;

class InputWarningsBar : public QWidget {
    Q_OBJECT
public:
    explicit InputWarningsBar(QWidget* parent = nullptr);
    void setWarnings(const QString& source, const QStringList& warnings);
    const QStringList& warnings() const { return warnings_; }
    QString summaryText() const;
    QListWidget* list() const { return list_; }
    void setExpanded(bool expanded);
    bool expanded() const;

signals:
    void dismissed();

protected:
    void resizeEvent(QResizeEvent*) override;

private:
    void elide(); // the summary to the label's width
    QStringList warnings_;
    QString summaryFull_;
    QLabel* summary_;
    QListWidget* list_;
    QPushButton* toggle_;
};

// "Adobe RGB (1998) (not converted)", "sRGB IEC61966-2.1", or "none": the
// colour profile as the statistics show it (a profile is sRGB when its description says so, the
// rule relume/image_io.h applies).
QString describeColorProfile(const QString& profile);

// The studio's hook: the banner in a top tool bar of the window, following the session's opens.
InputWarningsBar* installInputWarnings(QMainWindow* window, StudioSession* session);

} // namespace relume::ui
