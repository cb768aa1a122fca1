#include "widgets/input_warnings_bar.h"

#include "session/session_types.h"
#include "session/studio_session.h"

#include <QFileInfo>
#include <QHBoxLayout>
#include <QLabel>
#include <QListWidget>
#include <QMainWindow>
#include <QPushButton>
#include <QResizeEvent>
#include <QStyle>
#include <QToolBar>
#include <QVBoxLayout>

#include <algorithm>

namespace relume::ui {

InputWarningsBar::InputWarningsBar(QWidget* parent) : QWidget(parent) {
    setObjectName(QStringLiteral("inputWarnings"));
    setAttribute(Qt::WA_StyledBackground, true);
    setStyleSheet(
        QStringLiteral("#inputWarnings { background: #fff4ce; border: 1px solid #e0c060;"
                       " border-radius: 3px; } #inputWarnings QLabel { color: #3d3000; }"));
    auto* top = new QVBoxLayout(this);
    top->setContentsMargins(8, 4, 8, 4);
    top->setSpacing(4);
    auto* row = new QHBoxLayout;
    auto* icon = new QLabel(this);
    icon->setPixmap(style()->standardIcon(QStyle::SP_MessageBoxWarning).pixmap(18, 18));
    summary_ = new QLabel(this);
    summary_->setObjectName(QStringLiteral("inputWarningsSummary"));
    summary_->setTextInteractionFlags(Qt::TextSelectableByMouse);
    summary_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);
    toggle_ = new QPushButton(tr("Show All"), this);
    toggle_->setCheckable(true);
    auto* dismiss = new QPushButton(tr("Dismiss"), this);
    row->addWidget(icon);
    row->addWidget(summary_, 1);
    row->addWidget(toggle_);
    row->addWidget(dismiss);
    top->addLayout(row);
    list_ = new QListWidget(this);
    list_->setWordWrap(true);
    list_->setMaximumHeight(120);
    list_->hide();
    top->addWidget(list_);
    connect(toggle_, &QPushButton::toggled, this, &InputWarningsBar::setExpanded);
    connect(dismiss, &QPushButton::clicked, this, [this] {
        hide();
        emit dismissed();
    });
}

void InputWarningsBar::setWarnings(const QString& source, const QStringList& warnings) {
    warnings_ = warnings;
    list_->clear();
    list_->addItems(warnings);
    list_->setMaximumHeight(
        std::min(120, int(warnings.size()) * (list_->fontMetrics().height() + 4) + 8));
    const QString name =
        QFileInfo(source).fileName().isEmpty() ? source : QFileInfo(source).fileName();
    summaryFull_.clear();
    if (!warnings.isEmpty()) {
        const QString head = warnings.size() == 1 ? tr("Reading %1: %2").arg(name, warnings[0])
                                                  : tr("%1 warnings reading %2. First: %3")
                                                        .arg(warnings.size())
                                                        .arg(name, warnings[0]);
        summaryFull_ = head;
        summary_->setToolTip(warnings.join(QLatin1Char('\n')));
    }
    toggle_->setVisible(warnings.size() > 1);
    setExpanded(false);
    elide();
}

QString InputWarningsBar::summaryText() const {
    return summaryFull_;
}

void InputWarningsBar::elide() {
    summary_->setText(summary_->fontMetrics().elidedText(summaryFull_, Qt::ElideRight,
                                                         std::max(40, summary_->width())));
}

void InputWarningsBar::resizeEvent(QResizeEvent* e) {
    QWidget::resizeEvent(e);
    elide();
}

void InputWarningsBar::setExpanded(bool expanded) {
    list_->setVisible(expanded && !warnings_.isEmpty());
    toggle_->blockSignals(true);
    toggle_->setChecked(expanded);
    toggle_->blockSignals(false);
    toggle_->setText(expanded ? tr("Hide") : tr("Show All"));
    // The tool bar holding the banner takes its new height.
    updateGeometry();
    if (parentWidget()) {
        parentWidget()->updateGeometry();
        parentWidget()->adjustSize();
    }
}

bool InputWarningsBar::expanded() const {
    return !list_->isHidden();
}

QString describeColorProfile(const QString& profile) {
    if (profile.isEmpty())
        return QObject::tr("none");
    if (profile.contains(QLatin1String("srgb"), Qt::CaseInsensitive))
        return profile;
    return QObject::tr("%1 (not converted)").arg(profile);
}

InputWarningsBar* installInputWarnings(QMainWindow* window, StudioSession* session) {
    auto* bar = new QToolBar(QObject::tr("Input Warnings"), window);
    bar->setObjectName(QStringLiteral("inputWarningsToolBar"));
    bar->setMovable(false);
    bar->setFloatable(false);
    bar->toggleViewAction()->setVisible(false);
    auto* w = new InputWarningsBar(bar);
    bar->addWidget(w);
    window->addToolBar(Qt::TopToolBarArea, bar);
    bar->hide();
    QObject::connect(w, &InputWarningsBar::dismissed, bar, &QWidget::hide);
    QObject::connect(session, &StudioSession::opened, bar, [bar, w](const DataInfo& info) {
        w->setWarnings(info.source, info.warnings);
        w->show();
        bar->setVisible(!info.warnings.isEmpty());
    });
    return w;
}

} // namespace relume::ui
