#include "panels/settings/settings_panel.h"

#include "util/format.h"
#include "widgets/labeled_slider.h"

#include <QComboBox>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QLabel>
#include <QPushButton>
#include <QSignalBlocker>
#include <QVBoxLayout>

#include <algorithm>

namespace relume::ui {

namespace {
QLabel* figureLabel(QWidget* parent) {
    auto* l = new QLabel(QStringLiteral("-"), parent);
    QFont f = l->font();
    f.setPointSizeF(f.pointSizeF() * 1.35);
    f.setBold(true);
    l->setFont(f);
    l->setAlignment(Qt::AlignCenter);
    l->setTextInteractionFlags(Qt::TextSelectableByMouse);
    return l;
}
} // namespace

SettingsPanel::SettingsPanel(QWidget* parent) : QWidget(parent) {
    // Figures first: they must stay visible however small the dock gets.
    auto* figures = new QGroupBox(tr("Current encode"), this);
    auto* fg = new QGridLayout(figures);
    size_ = figureLabel(figures);
    ratio_ = figureLabel(figures);
    psnr_ = figureLabel(figures);
    psnr_->setObjectName(QStringLiteral("psnrLabel"));
    int col = 0;
    for (auto [name, label] : {std::pair{tr("Bundle"), size_}, std::pair{tr("Ratio"), ratio_},
                               std::pair{tr("PSNR"), psnr_}}) {
        auto* caption = new QLabel(name, figures);
        caption->setAlignment(Qt::AlignCenter);
        fg->addWidget(caption, 0, col);
        fg->addWidget(label, 1, col);
        ++col;
    }
    state_ = new QLabel(figures);
    state_->setAlignment(Qt::AlignCenter);
    state_->setWordWrap(true);
    fg->addWidget(state_, 2, 0, 1, 3);

    auto* controls = new QGroupBox(tr("Bit rates"), this);
    auto* cl = new QVBoxLayout(controls);
    k_ = new LabeledSlider(tr("k"), 1, 64, 1, 0, QString(), controls);
    k_->setToolTips(tr("Components kept per block (per channel when separated)"));
    rateEigen_ =
        new LabeledSlider(QStringLiteral("R_B"), 0.25, 8.0, 0.25, 2, tr(" bits"), controls);
    rateEigen_->setToolTips(tr("Eigenimage bits per pixel, split Y : Cr : Cb = 2 : 1 : 1"));
    rateCoeff_ =
        new LabeledSlider(QStringLiteral("R_A"), 0.5, 10.0, 0.25, 2, tr(" bits"), controls);
    rateCoeff_->setToolTips(tr("Bits per relighting coefficient"));
    rateMean_ = new LabeledSlider(tr("Mean"), 0.5, 8.0, 0.25, 2, tr(" bits"), controls);
    rateMean_->setToolTips(tr("Mean-image bits per pixel, split Y : Cr : Cb = 2 : 1 : 1"));
    k_->setObjectName(QStringLiteral("kSlider"));
    k_->slider()->setObjectName(QStringLiteral("kSliderBar"));
    // Align the labels of the four sliders.
    int labelWidth = 0;
    for (auto* s : {k_, rateEigen_, rateCoeff_, rateMean_})
        labelWidth = std::max(labelWidth, s->label()->sizeHint().width());
    for (auto* s : {k_, rateEigen_, rateCoeff_, rateMean_}) {
        s->label()->setMinimumWidth(labelWidth);
        cl->addWidget(s);
        connect(s, &LabeledSlider::valueChanged, this, &SettingsPanel::emitChanged);
    }
    auto* form = new QFormLayout;
    block_ = new QComboBox(controls);
    for (int b : {8, 16, 32})
        block_->addItem(tr("%1 × %1").arg(b), b);
    block_->setToolTip(tr("Block (tile) size: one PCA per block"));
    color_ = new QComboBox(controls);
    color_->addItem(tr("Mixed (Y Cr Cb in one PCA)"), int(relume::ColorMode::Mixed));
    color_->addItem(tr("Separated (one PCA per channel)"), int(relume::ColorMode::Separated));
    form->addRow(tr("Block size"), block_);
    form->addRow(tr("Colour"), color_);
    cl->addLayout(form);
    reset_ = new QPushButton(tr("Suggested setting (k 9, R_B 3, R_A 4, mean 3)"), controls);
    cl->addWidget(reset_);
    readOnly_ = new QLabel(controls);
    readOnly_->setWordWrap(true);
    readOnly_->hide();
    cl->addWidget(readOnly_);
    connect(block_, &QComboBox::currentIndexChanged, this, &SettingsPanel::emitChanged);
    connect(color_, &QComboBox::currentIndexChanged, this, &SettingsPanel::emitChanged);
    connect(reset_, &QPushButton::clicked, this, [this] {
        relume::EncodeSettings s = settings();
        s.k = 9;
        s.rateEigen = 3.0;
        s.rateCoeff = 4.0;
        s.rateMean = 3.0;
        s.block = 16;
        s.color = relume::ColorMode::Mixed;
        setSettings(s);
        emitChanged();
    });

    auto* top = new QVBoxLayout(this);
    top->setContentsMargins(4, 4, 4, 4);
    top->addWidget(figures);
    top->addWidget(controls);
    top->addStretch(1);
    setSettings(relume::EncodeSettings{});
    clearFigures();
}

relume::EncodeSettings SettingsPanel::settings() const {
    relume::EncodeSettings s = base_;
    s.k = int(std::lround(k_->value()));
    s.rateEigen = rateEigen_->value();
    s.rateCoeff = rateCoeff_->value();
    s.rateMean = rateMean_->value();
    s.block = block_->currentData().toInt();
    s.color = relume::ColorMode(color_->currentData().toInt());
    return s;
}

void SettingsPanel::setSettings(const relume::EncodeSettings& s) {
    base_ = s;
    k_->setValue(s.k);
    rateEigen_->setValue(s.rateEigen);
    rateCoeff_->setValue(s.rateCoeff);
    rateMean_->setValue(s.rateMean);
    const QSignalBlocker b1(block_), b2(color_);
    const int bi = block_->findData(s.block);
    block_->setCurrentIndex(bi >= 0 ? bi : 1);
    color_->setCurrentIndex(std::max(0, color_->findData(int(s.color))));
}

void SettingsPanel::setMaxK(int maxK) {
    k_->setRange(1, std::max(1, maxK));
}

void SettingsPanel::setEditable(bool editable, const QString& why) {
    for (QWidget* w : std::initializer_list<QWidget*>{k_, rateEigen_, rateCoeff_, rateMean_, block_,
                                                      color_, reset_})
        w->setEnabled(editable);
    readOnly_->setText(why);
    readOnly_->setVisible(!editable && !why.isEmpty());
}

void SettingsPanel::setEncoding(bool encoding) {
    if (encoding)
        state_->setText(tr("Encoding…"));
}

void SettingsPanel::clearFigures() {
    size_->setText(QStringLiteral("-"));
    ratio_->setText(QStringLiteral("-"));
    psnr_->setText(QStringLiteral("-"));
    state_->setText(tr("Nothing open"));
}

void SettingsPanel::showSnapshot(const SnapshotPtr& snap) {
    if (!snap) {
        clearFigures();
        return;
    }
    const auto& st = snap->stats();
    size_->setText(formatBytes(st.bundleBytes));
    ratio_->setText(formatRatio(st.ratio));
    psnr_->setText(snap->evaluated() ? formatDb(snap->psnr()) : tr("n/a"));
    psnr_->setToolTip(snap->evaluated() ? tr("PSNR over all images on the 8-bit view")
                                        : tr("A bundle alone has no originals to measure against"));
    state_->setText(
        snap->fromBundle
            ? tr("Bundle decoded in %1").arg(formatSeconds(snap->encodeSeconds))
            : tr("Encoded in %1 · relight %2")
                  .arg(formatSeconds(snap->encodeSeconds), formatSeconds(snap->relightSeconds)));
}

void SettingsPanel::emitChanged() {
    emit settingsChanged(settings());
}

} // namespace relume::ui
