// The start screen: open a data set (.lp or folder), a bundle or the built-in sample scene,
// or one of the recent files. Files can also be dropped on the window.
#pragma once

#include <QWidget>

class QListWidget;

namespace relume::ui {

class StartPage : public QWidget {
    Q_OBJECT
public:
    explicit StartPage(QWidget* parent = nullptr);
    void setRecentFiles(const QStringList& files);

signals:
    void openFileRequested();
    void openFolderRequested();
    void openSampleRequested(int width, int height, int thetas, int phis);
    void openPathRequested(const QString& path);
    void helpRequested();

private:
    QListWidget* recent_;
};

} // namespace relume::ui
