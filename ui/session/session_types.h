// Immutable values the worker hands to the GUI thread. Everything here is built on the worker
// and never changed afterwards, so the GUI may read it while the worker keeps its own copies.
#pragma once

#include "relume/encoder.h"
#include "relume/model.h"
#include "relume/relight.h"

#include <QMetaType>
#include <QString>
#include <QStringList>

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

namespace relume::ui {

class TileStreamer;

// What was opened.
struct DataInfo {
    QString source;          // the path as opened, or "sample"
    QString title;           // short name for the window title
    bool fromBundle = false; // a .relume bundle: no source images
    bool hasImages = false;  // re-encoding, PSNR and comparisons need the source images
    int width = 0, height = 0, count = 0;
    bool isGrid = false;
    int p = 0, q = 0;
    QString format;          // e.g. "8-bit sRGB"
    uint64_t inputBytes = 0; // m * W * H * 3 at 8 bits
    uint64_t fileBytes = 0;  // bytes of the input image files (0: in memory, or a bundle)
    double loadSeconds = 0;
    std::vector<Eigen::Vector3d> directions;
    QString colorProfile; // the images' embedded ICC profile ("": none; DataSet::colorProfile)
    QStringList warnings; // what was read otherwise than as written (DataSet::warnings)
    QStringList names;    // the images' file names as in the light file (empty for a bundle)
};

// What an encode request aims at: the sliders as they are (Manual), or a PSNR or a bundle size
// that rate control (relume::encodeToTarget) reaches: under profile rd by searching the quality
// (and raising k when it must), under paper by shifting R_B, R_A and the mean rate.
enum class RateMode { Manual = 0, TargetPsnr = 1, TargetSize = 2 };

struct RateGoal {
    RateMode mode = RateMode::Manual;
    double psnr = 36.0;  // dB, for TargetPsnr
    double bytes = 64e3; // bytes, for TargetSize
    bool manual() const { return mode == RateMode::Manual; }
    double target() const { return mode == RateMode::TargetSize ? bytes : psnr; }
};

// How a rate-controlled encode went (used = false for a plain encode).
struct RateControlInfo {
    bool used = false;
    RateMode mode = RateMode::Manual;
    double target = 0; // dB or bytes
    int trials = 0;    // trial encodes run
    bool reached = false;
    QString note; // why not, when not reached
};

// One tiled plane of the model: a mean channel or one eigenimage channel.
struct PlaneSummary {
    bool mean = false;
    int comp = 0;            // component (eigenimages only)
    int order = 0;           // its order within its channel (separated: comp modulo k)
    int channel = 0;         // 0 Y, 1 Cr, 2 Cb
    double energy = 0;       // sum of squares of the plane (an eigenimage: sum of s_j over tiles)
    double meanSingular = 0; // mean over tiles of the singular value of this order
    double rate = 0;         // bits per pixel it was coded with (0: unknown)
    float maxAbs = 0;        // for the colour map
};

// What a snapshot's panels show beyond its model: one timed CPU frame and the plane summaries.
struct SnapshotDetails {
    double relightSeconds = 0;        // one CPU frame with one light, all threads (0: not timed)
    std::vector<PlaneSummary> planes; // mean Y, Cr, Cb, then every component's planes
};

// Details made once, on first use, from any thread (the others wait for them). An encode's are
// made on the worker with its snapshot; an opened bundle's when its panels first ask, after its
// first frame is on screen (the timing frame and the summaries took 6-15 ms before it).
class LazyDetails {
public:
    explicit LazyDetails(std::function<SnapshotDetails()> make) : make_(std::move(make)) {}
    const SnapshotDetails& get() const {
        std::call_once(once_, [this] {
            value_ = make_();
            make_ = nullptr; // what it held (the engine, the model) is no longer needed here
            ready_ = true;
        });
        return value_;
    }
    // Whether they have been made (without making them).
    bool ready() const { return ready_; }

private:
    mutable std::once_flag once_;
    mutable std::function<SnapshotDetails()> make_;
    mutable SnapshotDetails value_;
    mutable std::atomic<bool> ready_{false};
};

// The result of one encode (or of opening a bundle).
struct EncodeSnapshot {
    int serial = 0;
    relume::EncodeSettings settings;
    bool fromBundle = false;
    std::shared_ptr<const relume::EncodeResult> result;
    std::shared_ptr<const relume::Model> model;          // aliases result->model
    std::shared_ptr<const relume::RelightEngine> engine; // over model
    double encodeSeconds = 0; // wall time of the encode (decode time for a bundle)
    std::shared_ptr<const LazyDetails> lazyDetails; // set by the builders (null: none)
    RateControlInfo rateControl; // a target mode's search; settings are the ones it chose
    // A tiled bundle (session/tiled_snapshot.h): `model` is its overview, this streams the
    // full-resolution tiles the preview shows (null for anything else).
    std::shared_ptr<TileStreamer> tiled;

    // The details (made now if they were not yet: see LazyDetails).
    const SnapshotDetails& details() const {
        static const SnapshotDetails none;
        return lazyDetails ? lazyDetails->get() : none;
    }
    double relightSeconds() const { return details().relightSeconds; }
    const std::vector<PlaneSummary>& planes() const { return details().planes; }

    const relume::EncodeStats& stats() const { return result->stats; }
    bool evaluated() const { return result && result->stats.evaluated; }
    double psnr() const { return evaluated() ? result->stats.metrics.psnr : 0.0; }
};
using SnapshotPtr = std::shared_ptr<const EncodeSnapshot>;

// The error plots' axes: k and the quality under profile rd, k, R_B and R_A under paper.
enum class SweepAxis { K = 0, RateEigen = 1, RateCoeff = 2, Quality = 3 };
constexpr int kSweepAxes = 4;

// One background encode of the error plots.
struct SweepPoint {
    SweepAxis axis = SweepAxis::K;
    double value = 0;
    relume::EncodeSettings settings;
    double psnr = 0;
    uint64_t bytes = 0;
    double ratio = 0;
    double encodeSeconds = 0;
    bool pcaReused = false; // the encode reused a PCA kept from an earlier one
};

// One encode the user asked for (the error-against-time plot and the history).
struct HistoryEntry {
    relume::EncodeSettings settings; // as asked for
    int block = 0;                   // the block coded (settings.block, or what auto chose)
    double psnr = 0;
    uint64_t bytes = 0;
    double ratio = 0;
    double encodeSeconds = 0;
    double relightSeconds = 0;
};

// Eigenimages before quantisation, same layout as Model::eigenYcc.
struct EigenReference {
    QString key; // settingsKey() of the PCA part of the settings
    int components = 0;
    int paddedWidth = 0, paddedHeight = 0;
    std::vector<float> eigenYcc;
};
using EigenReferencePtr = std::shared_ptr<const EigenReference>;

// A canonical string of the settings (cache key). Only what the profile uses: under rd the
// rates and the split are ignored, under paper the quality.
QString settingsKey(const relume::EncodeSettings& s);
// The PCA part only: what the unquantised eigenimages depend on (the coded domain too).
QString pcaKey(const relume::EncodeSettings& s);
// Readable one-line description ("k = 9, ..."; the profile's knobs only).
// The block asked for: its size, "auto", or with codedBlock (the block the encode coded, 0: not
// known) "32 (auto)".
QString blockText(const relume::EncodeSettings& s, int codedBlock = 0);
// codedBlock as for blockText.
QString describeSettings(const relume::EncodeSettings& s, int codedBlock = 0);
// "Rd (default)" / "Paper (as published)".
QString profileLabel(relume::Profile p);
// What rate control chose: "quality 40.5 dB (k 32)" under rd, "R_B 2.50, R_A 3.50, mean 2.50"
// under paper.
QString describeChoice(const relume::EncodeSettings& s);
HistoryEntry historyEntryOf(const EncodeSnapshot& snap);
// Mean components kept per block and PCA group (the rank map's mean; k when the rank is fixed).
double meanRankOf(const relume::Model& model);
// "Target 36.00 dB: reached 36.08 dB in 3 trial encodes", empty when not rate controlled.
// Not reached: "Target 40.00 dB NOT reached: kept 30.45 dB after 6 trial encodes. To reach it:
// raise the k cap, or aim at 30.45 dB or less."
QString describeRateControl(const EncodeSnapshot& snap);
// Why a target was not reached (the search's note) and the settings it chose, for a tooltip.
QString describeRateControlWhy(const EncodeSnapshot& snap);

} // namespace relume::ui

Q_DECLARE_METATYPE(relume::ui::SnapshotPtr)
Q_DECLARE_METATYPE(relume::ui::DataInfo)
Q_DECLARE_METATYPE(relume::ui::SweepPoint)
Q_DECLARE_METATYPE(relume::ui::HistoryEntry)
Q_DECLARE_METATYPE(relume::ui::EigenReferencePtr)
