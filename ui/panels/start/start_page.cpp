#include "panels/start/start_page.h"

#include "util/app_icon.h"

#include <QDir>
#include <QFileInfo>
#include <QGridLayout>
#include <QGroupBox>
#include <QLabel>
#include <QListWidget>
#include <QPushButton>
#include <QVBoxLayout>

namespace relume::ui {

StartPage::StartPage(QWidget* parent) : QWidget(parent) {
    auto* icon = new QLabel(this);
    icon->setPixmap(appIcon().pixmap(96, 96));
    auto* title = new QLabel(tr("<h1>Relume Studio</h1>"
                                "<p>Tune the compression of a relighting data set while seeing "
                                "what it costs and what it breaks.</p>"),
                             this);
    title->setWordWrap(true);
    auto* head = new QHBoxLayout;
    head->addWidget(icon);
    head->addWidget(title, 1);

    auto* open = new QGroupBox(tr("Open"), this);
    auto* ol = new QVBoxLayout(open);
    auto* file = new QPushButton(tr("Open data set (.lp) or bundle (.relume)…"), open);
    auto* folder = new QPushButton(tr("Open folder holding a .lp…"), open);
    auto* sampleSmall =
        new QPushButton(tr("Sample scene, 128 × 128, 10 × 12 lights (quick)"), open);
    auto* sampleLarge = new QPushButton(tr("Sample scene, 256 × 256, 20 × 24 lights"), open);
    sampleSmall->setObjectName(QStringLiteral("sampleButton"));
    for (auto* b : {file, folder, sampleSmall, sampleLarge}) {
        b->setMinimumHeight(b->sizeHint().height() + 8);
        ol->addWidget(b);
    }
    auto* hint =
        new QLabel(tr("Or drop a .lp file, a folder or a .relume bundle on the window."), open);
    hint->setWordWrap(true);
    ol->addWidget(hint);

    auto* help = new QPushButton(tr("Getting started…"), open);
    help->setObjectName(QStringLiteral("gettingStartedButton"));
    help->setToolTip(tr("A short tour: opening, compressing, looking closely, saving"));
    ol->addWidget(help);
    connect(help, &QPushButton::clicked, this, &StartPage::helpRequested);

    auto* recentBox = new QGroupBox(tr("Recent"), this);
    auto* rl = new QVBoxLayout(recentBox);
    recent_ = new QListWidget(recentBox);
    recent_->setToolTip(tr("Double-click to open"));
    recent_->setTextElideMode(Qt::ElideMiddle);
    recent_->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
    rl->addWidget(recent_);

    auto* columns = new QHBoxLayout;
    columns->addWidget(open, 1);
    columns->addWidget(recentBox, 1);
    auto* inner = new QWidget(this);
    inner->setMaximumWidth(900);
    auto* il = new QVBoxLayout(inner);
    il->addLayout(head);
    il->addLayout(columns, 1);
    auto* outer = new QGridLayout(this);
    outer->addWidget(inner, 0, 0, Qt::AlignCenter);

    connect(file, &QPushButton::clicked, this, &StartPage::openFileRequested);
    connect(folder, &QPushButton::clicked, this, &StartPage::openFolderRequested);
    connect(sampleSmall, &QPushButton::clicked, this,
            [this] { emit openSampleRequested(128, 128, 10, 12); });
    connect(sampleLarge, &QPushButton::clicked, this,
            [this] { emit openSampleRequested(256, 256, 20, 24); });
    connect(recent_, &QListWidget::itemActivated, this, [this](QListWidgetItem* item) {
        emit openPathRequested(item->data(Qt::UserRole).toString());
    });
}

void StartPage::setRecentFiles(const QStringList& files) {
    recent_->clear();
    for (const QString& f : files) {
        const QFileInfo fi(f);
        auto* item = new QListWidgetItem(fi.fileName() + QStringLiteral("  (") +
                                         fi.absoluteDir().dirName() + QStringLiteral(")"));
        item->setData(Qt::UserRole, f);
        item->setToolTip(f);
        recent_->addItem(item);
    }
    if (files.isEmpty())
        recent_->addItem(tr("(none yet)"));
}

} // namespace relume::ui
