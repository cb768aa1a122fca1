// The studio's help: a short "Getting started" page (resources/help/getting_started.html) and a
// What's-this text for each panel.
#pragma once

#include <QDialog>
#include <QString>

namespace relume::ui {

// The Getting started page, HTML (from the resources).
QString gettingStartedHtml();
// What's-this text of a dock panel (settings, lights, eigen, tiles, plots, stats); empty when
// the name is unknown.
QString panelWhatsThis(const QString& name);

class HelpDialog : public QDialog {
    Q_OBJECT
public:
    explicit HelpDialog(QWidget* parent = nullptr);
    QString html() const { return html_; }

private:
    QString html_;
};

} // namespace relume::ui
