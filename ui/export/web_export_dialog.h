// File → Export for Web Viewers…: the current bundle for OpenLIME / Relight's web viewer (a
// directory: info.json plus JPEG planes) or as a PTM 1.2 LRGB file for RTIViewer, with the
// options of relume-cli export. The work is the CLI's core calls (relume/web_export.h:
// webReference, then exportOpenLime or exportPtm), run on a pool thread. Those calls take no
// progress callback, so the progress shows the step (1 of 2: the bundle relit at the captured
// lights; 2 of 2: the model fitted, written and read back) and Stop takes effect when the step
// running ends. The files are written into a scratch folder (a scratch file for PTM) and moved
// into place only when the export completes: a stopped or failed export leaves nothing behind.
// When done the dialog shows the fitted model's PSNR and the files' PSNR against the bundle's
// relighting at the captured lights, as the CLI prints them.
#pragma once

#include "relume/model.h"
#include "relume/web_export.h"

#include <QDialog>
#include <QString>

#include <atomic>
#include <memory>
#include <optional>

class QCheckBox;
class QComboBox;
class QGroupBox;
class QLabel;
class QLineEdit;
class QProgressBar;
class QPushButton;
class QSpinBox;

namespace relume::ui {

class WebExportDialog : public QDialog {
    Q_OBJECT
public:
    enum class Format { OpenLime = 0, Ptm = 1 };

    // `stem` names the default output (stem_openlime/, stem.ptm) in `folder`. `tiledPath`: the
    // model is the overview of that tiled bundle, which exports as PTM only, tile by tile from
    // the file (relume::exportPtmTiled, with its progress; Stop takes effect within a tile).
    WebExportDialog(std::shared_ptr<const relume::Model> model, const QString& stem,
                    const QString& folder, QWidget* parent = nullptr,
                    const QString& tiledPath = QString());
    ~WebExportDialog() override;

    // The controls (for the tests as for the user).
    void setFormat(Format f);
    Format format() const;
    void setOutput(const QString& path);
    QString output() const;
    void setWebModel(relume::WebModel m);
    void setPlanes(int planes);
    void setRefine(int refine);
    void setResolution(int resolution); // 0: automatic
    void setQuality(int quality);       // 0: automatic
    void setDeepZoom(bool on, int tileSize = 254);
    void setDeblock(bool on);
    // The options as relume-cli export would take them; an empty string when valid, else why not.
    QString validate(relume::WebExportOptions* options = nullptr) const;

    void start(); // the Export button
    void stop();  // the Stop button
    bool running() const { return running_; }
    bool succeeded() const { return succeeded_; }
    QString resultText() const;
    QString errorText() const { return error_; }
    // The last completed export's figures (openlime or ptm).
    const std::optional<relume::WebExportReport>& openLimeReport() const { return olReport_; }
    const std::optional<relume::PtmReport>& ptmReport() const { return ptmReport_; }

signals:
    void finished(bool ok); // a run ended (ok: files written); also after Stop

protected:
    void closeEvent(QCloseEvent*) override;

public slots:
    void reject() override; // stops a run, then closes

public:
    struct Run; // one export's state, shared with its pool thread

private:
    void buildUi();
    void updateEnabled();
    void browse();
    void onStage(int step, const QString& stage);
    void onDone(const std::shared_ptr<Run>& run);

    std::shared_ptr<const relume::Model> model_;
    QString folder_, stem_;
    bool running_ = false, succeeded_ = false;
    QString error_;
    std::optional<relume::WebExportReport> olReport_;
    std::optional<relume::PtmReport> ptmReport_;
    QString writtenTo_;
    double seconds_ = 0;
    std::shared_ptr<Run> run_;

    QComboBox* format_ = nullptr;
    QLineEdit* output_ = nullptr;
    QGroupBox* modelBox_ = nullptr;
    QComboBox* webModel_ = nullptr;
    QSpinBox* planes_ = nullptr;
    QSpinBox* refine_ = nullptr;
    QSpinBox* resolution_ = nullptr;
    QSpinBox* quality_ = nullptr;
    QCheckBox* deepZoom_ = nullptr;
    QSpinBox* tileSize_ = nullptr;
    QCheckBox* deblock_ = nullptr;
    QString tiledPath_;
    QLabel* stage_ = nullptr;
    QProgressBar* progress_ = nullptr;
    QLabel* result_ = nullptr;
    QPushButton* export_ = nullptr;
    QPushButton* stop_ = nullptr;
    QPushButton* close_ = nullptr;
};

// The studio's hook: the dialog on the current bundle's model (non-modal, deleted when closed),
// or false (nothing shown) when there is no model.
bool openWebExportDialog(QWidget* parent, std::shared_ptr<const relume::Model> model,
                         const QString& stem, const QString& tiledPath = QString());

} // namespace relume::ui
