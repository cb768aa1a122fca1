#include "panels/settings/settings_panel.h"

#include "util/format.h"
#include "widgets/labeled_slider.h"

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QSignalBlocker>
#include <QVBoxLayout>

#include <algorithm>
#include <cmath>

namespace relume::ui {

namespace {
// Target sizes are entered in the units the figures are shown in (formatBytes: 1 KB = 1000 B).
constexpr double kUnitBytes[2] = {1e3, 1e6};
// The quality slider's span (dB); a quality set from outside it (rate control searches 10 to
// 70 dB) widens it while it is shown.
constexpr double kQualityMin = 20.0, kQualityMax = 56.0;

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
    fileRatio_ = figureLabel(figures);
    fileRatio_->setObjectName(QStringLiteral("fileRatioLabel"));
    ratio_->setToolTip(tr("Bundle against the raw pixels: m x W x H x 3 bytes (8-bit RGB)"));
    for (auto [name, label] :
         {std::pair{tr("Bundle"), size_}, std::pair{tr("Ratio raw"), ratio_},
          std::pair{tr("Ratio files"), fileRatio_}, std::pair{tr("PSNR"), psnr_}}) {
        auto* caption = new QLabel(name, figures);
        caption->setAlignment(Qt::AlignCenter);
        fg->addWidget(caption, 0, col);
        fg->addWidget(label, 1, col);
        ++col;
    }
    state_ = new QLabel(figures);
    state_->setAlignment(Qt::AlignCenter);
    state_->setWordWrap(true);
    fg->addWidget(state_, 2, 0, 1, 4);
    rateControl_ = new QLabel(figures);
    rateControl_->setObjectName(QStringLiteral("rateControlLabel"));
    rateControl_->setAlignment(Qt::AlignCenter);
    rateControl_->setWordWrap(true);
    rateControl_->hide();
    fg->addWidget(rateControl_, 3, 0, 1, 4);

    auto* controls = new QGroupBox(tr("Encoder"), this);
    auto* cl = new QVBoxLayout(controls);
    // Tight top and bottom: paper's controls fit a 768-pixel-high window without scrolling.
    {
        const QMargins m = cl->contentsMargins();
        cl->setContentsMargins(m.left(), 4, m.right(), 4);
        cl->setSpacing(4);
    }
    // Profile, then the rate mode: the sliders, or a target that rate control reaches.
    modeForm_ = new QFormLayout;
    modeForm_->setVerticalSpacing(4);
    auto* modeForm = modeForm_;
    profile_ = new QComboBox(controls);
    profile_->setObjectName(QStringLiteral("profileBox"));
    profile_->addItem(profileLabel(relume::Profile::Rd), int(relume::Profile::Rd));
    profile_->addItem(profileLabel(relume::Profile::Paper), int(relume::Profile::Paper));
    profile_->setToolTip(
        tr("Rd: one quality knob sets every quantiser step, weighted by how much each error "
           "shows; each block keeps the components worth their bits (k is the cap). Paper: the "
           "method as published (Lloyd-Max quantisers, R_B / R_A / mean rates); choosing it "
           "brings k 9 and a fixed rank"));
    mode_ = new QComboBox(controls);
    mode_->setObjectName(QStringLiteral("rateModeBox"));
    mode_->addItem(tr("Manual (the sliders)"), int(RateMode::Manual));
    mode_->addItem(tr("Target PSNR"), int(RateMode::TargetPsnr));
    mode_->addItem(tr("Target size"), int(RateMode::TargetSize));
    mode_->setToolTip(tr("Target modes search the quality (rd; k rises when the target needs "
                         "more components) or shift R_B, R_A and the mean rate together (paper) "
                         "until the bundle reaches the PSNR (within 0.3 dB) or the size (within "
                         "3% under); block size, colour and rank stay yours"));
    targetPsnr_ = new QDoubleSpinBox(controls);
    targetPsnr_->setObjectName(QStringLiteral("targetPsnrBox"));
    targetPsnr_->setRange(15.0, 70.0);
    targetPsnr_->setDecimals(2);
    targetPsnr_->setSingleStep(0.5);
    targetPsnr_->setSuffix(tr(" dB"));
    targetPsnr_->setKeyboardTracking(false);
    targetPsnr_->setToolTip(tr("PSNR over all images on the 8-bit view; the smallest bundle "
                               "within 0.3 dB of it"));
    targetSize_ = new QDoubleSpinBox(controls);
    targetSize_->setObjectName(QStringLiteral("targetSizeBox"));
    targetSize_->setKeyboardTracking(false);
    targetSize_->setToolTip(tr("Bundle size; the best PSNR within 3% under it"));
    sizeUnit_ = new QComboBox(controls);
    sizeUnit_->addItem(tr("KB"));
    sizeUnit_->addItem(tr("MB"));
    sizeUnit_->setToolTip(tr("1 KB = 1000 bytes, as in the figures above"));
    psnrRow_ = new QWidget(controls);
    auto* pr = new QHBoxLayout(psnrRow_);
    pr->setContentsMargins(0, 0, 0, 0);
    pr->addWidget(targetPsnr_, 1);
    sizeRow_ = new QWidget(controls);
    auto* sr = new QHBoxLayout(sizeRow_);
    sr->setContentsMargins(0, 0, 0, 0);
    sr->addWidget(targetSize_, 1);
    sr->addWidget(sizeUnit_);
    // The profile's suggested setting sits beside it (one row less on a small screen).
    reset_ = new QPushButton(tr("Suggested"), controls);
    reset_->setObjectName(QStringLiteral("resetButton"));
    auto* profileRow = new QWidget(controls);
    auto* pl = new QHBoxLayout(profileRow);
    pl->setContentsMargins(0, 0, 0, 0);
    pl->addWidget(profile_, 1);
    pl->addWidget(reset_);
    modeForm->addRow(tr("Profile"), profileRow);
    modeForm->addRow(tr("Mode"), mode_);
    modeForm->addRow(tr("Target"), psnrRow_);
    modeForm->addRow(tr("Target"), sizeRow_);
    cl->addLayout(modeForm);
    quality_ =
        new LabeledSlider(tr("Quality"), kQualityMin, kQualityMax, 0.5, 1, tr(" dB"), controls);
    quality_->setObjectName(QStringLiteral("qualitySlider"));
    quality_->setToolTips(tr("Profile rd: the nominal PSNR the quantisers aim at (every step "
                             "follows from it). Higher is better and larger; about 24 to 50 "
                             "is useful"));
    k_ = new LabeledSlider(tr("k (cap)"), 1, 64, 1, 0, QString(), controls);
    rateEigen_ =
        new LabeledSlider(QStringLiteral("R_B"), 0.25, 12.0, 0.25, 2, tr(" bits"), controls);
    rateEigen_->setToolTips(tr("Eigenimage bits per pixel, split Y : Cr : Cb = 2 : 1 : 1"));
    rateCoeff_ =
        new LabeledSlider(QStringLiteral("R_A"), 0.25, 12.0, 0.25, 2, tr(" bits"), controls);
    rateCoeff_->setToolTips(tr("Bits per relighting coefficient"));
    rateMean_ = new LabeledSlider(tr("Mean"), 0.25, 12.0, 0.25, 2, tr(" bits"), controls);
    rateMean_->setToolTips(tr("Mean-image bits per pixel, split Y : Cr : Cb = 2 : 1 : 1"));
    k_->setObjectName(QStringLiteral("kSlider"));
    k_->slider()->setObjectName(QStringLiteral("kSliderBar"));
    // Align the labels of the sliders (k's label is at its longest, "k (cap)", here).
    int labelWidth = 0;
    for (auto* s : {quality_, k_, rateEigen_, rateCoeff_, rateMean_})
        labelWidth = std::max(labelWidth, s->label()->sizeHint().width());
    for (auto* s : {quality_, k_, rateEigen_, rateCoeff_, rateMean_}) {
        s->label()->setMinimumWidth(labelWidth);
        cl->addWidget(s);
        connect(s, &LabeledSlider::valueChanged, this, &SettingsPanel::emitChanged);
    }
    form_ = new QFormLayout;
    form_->setVerticalSpacing(4);
    auto* form = form_;
    block_ = new QComboBox(controls);
    block_->addItem(tr("Auto"), 0);
    for (int b : {8, 16, 32})
        block_->addItem(tr("%1 × %1").arg(b), b);
    block_->setToolTip(
        tr("Block (tile) size: one PCA per block. Auto: under profile rd, 8, 16 "
           "or 32, whichever codes a sample of the image in fewer bits for its error "
           "(the report names the one chosen); 16 under paper"));
    color_ = new QComboBox(controls);
    color_->setObjectName(QStringLiteral("colorBox"));
    color_->addItem(tr("Mixed colour"), int(relume::ColorMode::Mixed));
    color_->addItem(tr("Separated"), int(relume::ColorMode::Separated));
    color_->setToolTip(tr("Mixed: Y, Cr and Cb in one PCA per block; separated: one PCA per "
                          "channel (profile paper only; rd codes mixed colour)"));
    domain_ = new QComboBox(controls);
    domain_->setObjectName(QStringLiteral("domainBox"));
    domain_->addItem(tr("Source's (stored or log)"), -1);
    domain_->addItem(tr("Stored values"), int(relume::CodedDomain::Stored));
    domain_->addItem(tr("Linear radiance"), int(relume::CodedDomain::Linear));
    domain_->addItem(tr("Log (for HDR)"), int(relume::CodedDomain::Log));
    domain_->setToolTip(tr("What profile rd codes: the stored values of 8/16-bit files, a log "
                           "curve for float files (the source's default), or linear radiance. "
                           "Light is added in linear radiance whatever the domain"));
    rank_ = new QComboBox(controls);
    rank_->setObjectName(QStringLiteral("rankBox"));
    rank_->addItem(tr("Adaptive (k is a cap)"), int(relume::RankMode::Adaptive));
    rank_->addItem(tr("Fixed (k everywhere)"), int(relume::RankMode::Fixed));
    rank_->setToolTip(tr("Adaptive: each block keeps the components worth their bits (0 to k; "
                         "see the rank map in Tiles). Fixed: k components everywhere"));
    // Block size and (paper) the colour mode share a row; rd codes mixed colour only.
    blockRow_ = new QWidget(controls);
    auto* bl = new QHBoxLayout(blockRow_);
    bl->setContentsMargins(0, 0, 0, 0);
    bl->addWidget(block_, 1);
    bl->addWidget(color_, 1);
    form->addRow(tr("Block size"), blockRow_);
    form->addRow(tr("Coded domain"), domain_);
    split_ = new QComboBox(controls);
    split_->setObjectName(QStringLiteral("splitBox"));
    split_->addItem(tr("Balanced"), int(relume::RateSplit::Balanced));
    split_->addItem(tr("Manual"), int(relume::RateSplit::Manual));
    split_->setToolTip(
        tr("Rate split. Balanced: the rates are a budget; the encoder moves bits between the "
           "mean, the eigenimages and the coefficients until each buys the same error per bit "
           "(Statistics shows the rates coded). Manual: exactly the rates as set, as the method "
           "publishes them. Choosing a rank mode picks its usual split: balanced with adaptive, "
           "manual with fixed"));
    // Rank and (paper) the rate split share a row.
    rankRow_ = new QWidget(controls);
    auto* rl = new QHBoxLayout(rankRow_);
    rl->setContentsMargins(0, 0, 0, 0);
    rl->addWidget(rank_, 3);
    rl->addWidget(split_, 2);
    // Combos that share a row take their part of it rather than their longest text's width.
    for (QComboBox* c : {profile_, block_, color_, rank_, split_}) {
        c->setSizeAdjustPolicy(QComboBox::AdjustToMinimumContentsLengthWithIcon);
        c->setMinimumContentsLength(6);
    }
    form->addRow(tr("Rank"), rankRow_);
    cl->addLayout(form);
    readOnly_ = new QLabel(controls);
    readOnly_->setWordWrap(true);
    readOnly_->hide();
    cl->addWidget(readOnly_);
    connect(profile_, &QComboBox::currentIndexChanged, this, [this] {
        // One encode for the profile and what it brings.
        showProfileDefaults(profile());
        updateEnabled();
        emitChanged();
    });
    connect(block_, &QComboBox::currentIndexChanged, this, &SettingsPanel::emitChanged);
    connect(color_, &QComboBox::currentIndexChanged, this, &SettingsPanel::emitChanged);
    connect(domain_, &QComboBox::currentIndexChanged, this, &SettingsPanel::emitChanged);
    connect(rank_, &QComboBox::currentIndexChanged, this, [this] {
        // A rank mode brings its usual split (one encode for both changes).
        const QSignalBlocker b(split_);
        split_->setCurrentIndex(split_->findData(
            int(relume::usualSplit(relume::RankMode(rank_->currentData().toInt())))));
        emitChanged();
    });
    connect(split_, &QComboBox::currentIndexChanged, this, &SettingsPanel::emitChanged);
    connect(mode_, &QComboBox::currentIndexChanged, this, [this] {
        updateEnabled();
        emitChanged();
    });
    connect(targetPsnr_, &QDoubleSpinBox::valueChanged, this, [this] {
        if (!rateGoal().manual())
            emitChanged();
    });
    connect(targetSize_, &QDoubleSpinBox::valueChanged, this, [this] {
        targetBytes_ =
            targetSize_->value() * kUnitBytes[std::clamp(sizeUnit_->currentIndex(), 0, 1)];
        if (!rateGoal().manual())
            emitChanged();
    });
    connect(sizeUnit_, &QComboBox::currentIndexChanged, this, [this](int unit) {
        // The same size in the new unit: nothing to re-encode.
        const QSignalBlocker b(targetSize_);
        showTargetSize(unit);
    });
    connect(reset_, &QPushButton::clicked, this, [this] {
        // The profile's suggested setting: rd's defaults, or the method as published.
        relume::EncodeSettings s = settings();
        const relume::EncodeSettings defaults;
        s.block = s.profile == relume::Profile::Rd ? defaults.block : 16;
        s.color = relume::ColorMode::Mixed;
        if (s.profile == relume::Profile::Rd) {
            s.quality = defaults.quality;
            s.k = defaults.k;
            s.domain.reset();
            s.rank = relume::RankMode::Adaptive;
        } else {
            s.k = 9;
            s.rates.eigen = 3.0;
            s.rates.coeff = 4.0;
            s.rates.mean = 3.0;
            s.rank = relume::RankMode::Fixed;
        }
        s.split.reset();
        setSettings(s);
        emitChanged();
    });

    auto* top = new QVBoxLayout(this);
    top->setContentsMargins(4, 4, 4, 4);
    top->addWidget(figures);
    top->addWidget(controls);
    top->addStretch(1);
    setSettings(relume::EncodeSettings{});
    setRateGoal(RateGoal{});
    clearFigures();
}

relume::Profile SettingsPanel::profile() const {
    return relume::Profile(profile_->currentData().toInt());
}

void SettingsPanel::showProfileDefaults(relume::Profile p) {
    const QSignalBlocker b1(rank_), b2(split_), b3(color_);
    if (p == relume::Profile::Paper) {
        k_->setValue(9);
        rank_->setCurrentIndex(rank_->findData(int(relume::RankMode::Fixed)));
    } else {
        k_->setValue(relume::EncodeSettings{}.k); // clamped to the lights the data set has
        rank_->setCurrentIndex(rank_->findData(int(relume::RankMode::Adaptive)));
        color_->setCurrentIndex(color_->findData(int(relume::ColorMode::Mixed)));
    }
    split_->setCurrentIndex(
        split_->findData(int(relume::usualSplit(relume::RankMode(rank_->currentData().toInt())))));
}

relume::EncodeSettings SettingsPanel::settings() const {
    relume::EncodeSettings s = base_;
    s.profile = profile();
    s.quality = quality_->value();
    const int domain = domain_->currentData().toInt();
    if (domain < 0)
        s.domain.reset();
    else
        s.domain = relume::CodedDomain(domain);
    s.k = int(std::lround(k_->value()));
    s.rates.eigen = rateEigen_->value();
    s.rates.coeff = rateCoeff_->value();
    s.rates.mean = rateMean_->value();
    s.block = block_->currentData().toInt();
    // The rd profile codes mixed channels only.
    s.color = s.profile == relume::Profile::Rd ? relume::ColorMode::Mixed
                                               : relume::ColorMode(color_->currentData().toInt());
    s.rank = relume::RankMode(rank_->currentData().toInt());
    s.split = relume::RateSplit(split_->currentData().toInt());
    return s;
}

RateGoal SettingsPanel::rateGoal() const {
    RateGoal g;
    g.mode = RateMode(mode_->currentData().toInt());
    g.psnr = targetPsnr_->value();
    g.bytes = targetBytes_;
    return g;
}

void SettingsPanel::setRateGoal(const RateGoal& g) {
    const QSignalBlocker b1(mode_), b2(targetPsnr_), b3(targetSize_), b4(sizeUnit_);
    mode_->setCurrentIndex(std::max(0, mode_->findData(int(g.mode))));
    targetPsnr_->setValue(g.psnr);
    targetBytes_ = std::max(g.bytes, 100.0);
    const int unit = targetBytes_ >= 1e6 ? 1 : 0;
    sizeUnit_->setCurrentIndex(unit);
    showTargetSize(unit);
    updateEnabled();
}

void SettingsPanel::showTargetSize(int unit) {
    unit = std::clamp(unit, 0, 1);
    targetSize_->setDecimals(unit == 0 ? 1 : 3);
    targetSize_->setRange(unit == 0 ? 0.1 : 0.001, unit == 0 ? 1e8 : 1e5);
    targetSize_->setValue(targetBytes_ / kUnitBytes[unit]);
}

void SettingsPanel::setSettings(const relume::EncodeSettings& s) {
    base_ = s;
    k_->setValue(s.k);
    quality_->setRange(std::min(kQualityMin, std::floor(s.quality)),
                       std::max(kQualityMax, std::ceil(s.quality)));
    quality_->setValue(s.quality);
    rateEigen_->setValue(s.rates.eigen);
    rateCoeff_->setValue(s.rates.coeff);
    rateMean_->setValue(s.rates.mean);
    const QSignalBlocker b0(profile_), b1(block_), b2(color_), b3(rank_), b4(split_), b5(domain_);
    profile_->setCurrentIndex(std::max(0, profile_->findData(int(s.profile))));
    const int bi = block_->findData(s.block);
    block_->setCurrentIndex(bi >= 0 ? bi : block_->findData(16));
    const relume::ColorMode color =
        s.profile == relume::Profile::Rd ? relume::ColorMode::Mixed : s.color;
    color_->setCurrentIndex(std::max(0, color_->findData(int(color))));
    domain_->setCurrentIndex(std::max(0, domain_->findData(s.domain ? int(*s.domain) : -1)));
    rank_->setCurrentIndex(std::max(0, rank_->findData(int(s.rank))));
    split_->setCurrentIndex(std::max(0, split_->findData(int(relume::effectiveSplit(s)))));
    updateEnabled();
}

void SettingsPanel::setMaxK(int maxK) {
    k_->setRange(1, std::max(1, maxK));
}

void SettingsPanel::setEditable(bool editable, const QString& why) {
    editable_ = editable;
    updateEnabled();
    readOnly_->setText(why);
    readOnly_->setVisible(!editable && !why.isEmpty());
}

void SettingsPanel::updateEnabled() {
    const RateMode mode = RateMode(mode_->currentData().toInt());
    const bool manual = mode == RateMode::Manual;
    const bool paper = profile() == relume::Profile::Paper;
    for (QWidget* w :
         std::initializer_list<QWidget*>{profile_, k_, block_, color_, rank_, split_, domain_,
                                         reset_, mode_, targetPsnr_, targetSize_, sizeUnit_})
        w->setEnabled(editable_);
    // The profile's controls only (rd codes mixed colour).
    color_->setVisible(paper);
    if (auto* label = qobject_cast<QLabel*>(form_->labelForField(blockRow_)))
        label->setText(paper ? tr("Block, colour") : tr("Block size"));
    // The profile's knobs only: the quality (rd) or the three rates and their split (paper).
    quality_->setVisible(!paper);
    for (LabeledSlider* r : {rateEigen_, rateCoeff_, rateMean_})
        r->setVisible(paper);
    split_->setVisible(paper);
    // Beside the split the rank says less (its tooltip says the rest).
    rank_->setItemText(rank_->findData(int(relume::RankMode::Adaptive)),
                       paper ? tr("Adaptive") : tr("Adaptive (k is a cap)"));
    rank_->setItemText(rank_->findData(int(relume::RankMode::Fixed)),
                       paper ? tr("Fixed") : tr("Fixed (k everywhere)"));
    if (auto* label = qobject_cast<QLabel*>(form_->labelForField(rankRow_)))
        label->setText(paper ? tr("Rank, split") : tr("Rank"));
    form_->setRowVisible(domain_, !paper);
    k_->label()->setText(paper ? tr("k") : tr("k (cap)"));
    k_->setToolTips(paper ? tr("Components kept per block (per channel when separated); the "
                               "cap per block when the rank is adaptive")
                          : tr("The most components a block may keep: each keeps those worth "
                               "their bits (at most the lights - 1)"));
    reset_->setToolTip(paper ? tr("Suggested setting of the method as published: k 9 in every "
                                  "block, R_B 3, R_A 4, mean 3 bits, 16 × 16 blocks, mixed")
                             : tr("Suggested setting: quality 38 dB, k up to 32, adaptive rank, "
                                  "16 × 16 blocks, the source's domain"));
    // In a target mode rate control sets the quality or the three rates; the sliders show what
    // it chose.
    const QString chosen = tr("Chosen by rate control (Mode: Manual to set it yourself)");
    for (LabeledSlider* r : {quality_, rateEigen_, rateCoeff_, rateMean_}) {
        const bool mine = (r == quality_) != paper;
        r->setEnabled(editable_ && manual && mine);
        r->setToolTip(manual ? QString() : chosen);
    }
    modeForm_->setRowVisible(psnrRow_, mode == RateMode::TargetPsnr);
    modeForm_->setRowVisible(sizeRow_, mode == RateMode::TargetSize);
}

void SettingsPanel::setEncoding(bool encoding) {
    if (encoding)
        state_->setText(tr("Encoding…"));
}

void SettingsPanel::clearFigures() {
    size_->setText(QStringLiteral("-"));
    ratio_->setText(QStringLiteral("-"));
    fileRatio_->setText(QStringLiteral("-"));
    psnr_->setText(QStringLiteral("-"));
    state_->setText(tr("Nothing open"));
    rateControl_->clear();
    rateControl_->hide();
}

void SettingsPanel::showSnapshot(const SnapshotPtr& snap) {
    if (!snap) {
        clearFigures();
        return;
    }
    const auto& st = snap->stats();
    size_->setText(formatBytes(st.bundleBytes));
    ratio_->setText(formatRatio(st.ratio));
    // Auto names the block it chose for the encode shown.
    block_->setItemText(block_->findData(0),
                        st.block.trial ? tr("Auto (%1 × %1)").arg(st.block.block) : tr("Auto"));
    if (fileBytes_ > 0 && st.bundleBytes > 0) {
        const double r = double(fileBytes_) / double(st.bundleBytes);
        const bool larger = st.bundleBytes >= fileBytes_;
        fileRatio_->setText(larger ? tr("%1 (larger)").arg(formatRatio(r)) : formatRatio(r));
        fileRatio_->setStyleSheet(larger ? QStringLiteral("color: #d08020;") : QString());
        fileRatio_->setToolTip(larger
                                   ? tr("The bundle (%1) is not smaller than the input files (%2)")
                                         .arg(formatBytes(st.bundleBytes), formatBytes(fileBytes_))
                                   : tr("Bundle against the input image files as read (%1)")
                                         .arg(formatBytes(fileBytes_)));
    } else {
        fileRatio_->setText(QStringLiteral("-"));
        fileRatio_->setStyleSheet(QString());
        fileRatio_->setToolTip(tr("No input files: a bundle, or a data set made in memory"));
    }
    psnr_->setText(snap->evaluated() ? formatDb(snap->psnr()) : tr("n/a"));
    psnr_->setToolTip(snap->evaluated() ? tr("PSNR over all images on the 8-bit view")
                                        : tr("A bundle alone has no originals to measure against"));
    state_->setText(
        snap->fromBundle
            ? tr("Bundle decoded in %1").arg(formatSeconds(snap->encodeSeconds))
            : tr("Encoded in %1 · relight %2")
                  .arg(formatSeconds(snap->encodeSeconds), formatSeconds(snap->relightSeconds())));
    if (snap->settings.profile == relume::Profile::Paper && !snap->fromBundle &&
        st.codingPasses > 0)
        state_->setText(state_->text() +
                        tr("\nRates asked R_B %1, R_A %2, mean %3 · coded R_B %4, R_A %5, mean %6")
                            .arg(snap->settings.rates.eigen, 0, 'f', 2)
                            .arg(snap->settings.rates.coeff, 0, 'f', 2)
                            .arg(snap->settings.rates.mean, 0, 'f', 2)
                            .arg(st.rates.eigen, 0, 'f', 2)
                            .arg(st.rates.coeff, 0, 'f', 2)
                            .arg(st.rates.mean, 0, 'f', 2));
    const QString rc = describeRateControl(*snap);
    rateControl_->setText(rc);
    rateControl_->setStyleSheet(snap->rateControl.used && !snap->rateControl.reached
                                    ? QStringLiteral("color: #e08a2a; font-weight: bold;")
                                    : QString());
    rateControl_->setVisible(!rc.isEmpty());
    rateControl_->setToolTip(rc.isEmpty() ? QString() : describeRateControlWhy(*snap));
}

void SettingsPanel::setInputFileBytes(uint64_t bytes) {
    fileBytes_ = bytes;
}

void SettingsPanel::emitChanged() {
    emit settingsChanged(settings());
}

} // namespace relume::ui
