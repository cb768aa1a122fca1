#include "util/help.h"

#include <QDialogButtonBox>
#include <QFile>
#include <QTextBrowser>
#include <QVBoxLayout>

namespace relume::ui {

QString gettingStartedHtml() {
    QFile f(QStringLiteral(":/relume/help/getting_started.html"));
    if (!f.open(QIODevice::ReadOnly))
        return QObject::tr("<p>The help page is missing from this build.</p>");
    return QString::fromUtf8(f.readAll());
}

QString panelWhatsThis(const QString& name) {
    if (name == QLatin1String("settings"))
        return QObject::tr(
            "<b>Compression</b><br>The codec's knobs. Profile <i>rd</i> has one quality (dB) and a "
            "cap on the components per block (k); profile <i>paper</i> the method as published, "
            "with the rates R<sub>B</sub> (eigenimages), R<sub>A</sub> (relighting "
            "coefficients) and the mean's, in bits per value. <i>Target PSNR</i> and <i>Target "
            "size</i> let rate control choose the knobs. Under the controls: the bundle size, the "
            "ratio against raw pixels and against the input files, and the PSNR.");
    if (name == QLatin1String("lights"))
        return QObject::tr(
            "<b>Lights</b><br>The preview's lights. The dome is the hemisphere seen from above: "
            "overhead in the centre, the horizon on the rim; the grey dots are the captured "
            "directions. Drag a light on the dome (or on the preview image), add or remove lights, "
            "and set their intensity and colour in the table (colours as 0–1, as R,G,B/255 or as "
            "#rrggbb).");
    if (name == QLatin1String("eigen"))
        return QObject::tr(
            "<b>Eigenimages</b><br>What the codec stores: the mean and, per block, the principal "
            "components of the images, tiled into planes. Compare each plane before and after "
            "quantisation (side by side or as a difference) and see its energy, share and the "
            "rate it was coded with.");
    if (name == QLatin1String("tiles"))
        return QObject::tr(
            "<b>Tiles</b><br>The image cut into the codec's blocks, named (column, row) as the "
            "command line names them. Colour the grid by error, by bytes or by the rank kept in "
            "each block, and pick a tile to see its figures.");
    if (name == QLatin1String("plots"))
        return QObject::tr(
            "<b>Error plots</b><br>PSNR against each knob (k, the quality or the rates), "
            "computed by background encodes after the first encode of a data set (a bundle has "
            "no images to encode), and the error against time of the encodes you ran.");
    if (name == QLatin1String("stats"))
        return QObject::tr(
            "<b>Statistics</b><br>Every figure of the current encode: the settings asked for and "
            "the rates coded, sizes and ratios, error metrics, the worst image and tile, and the "
            "time of each phase. The history lists your encodes; apply one to go back to it.");
    return {};
}

HelpDialog::HelpDialog(QWidget* parent) : QDialog(parent), html_(gettingStartedHtml()) {
    setWindowTitle(tr("Getting started"));
    setObjectName(QStringLiteral("gettingStartedDialog"));
    auto* text = new QTextBrowser(this);
    text->setHtml(html_);
    text->setOpenExternalLinks(true);
    auto* buttons = new QDialogButtonBox(QDialogButtonBox::Close, this);
    connect(buttons, &QDialogButtonBox::rejected, this, &QDialog::reject);
    auto* layout = new QVBoxLayout(this);
    layout->addWidget(text, 1);
    layout->addWidget(buttons);
    resize(640, 560);
}

} // namespace relume::ui
