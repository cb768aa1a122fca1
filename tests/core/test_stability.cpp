// Numerical stability on stiff and extreme data sets, all built in the test (no files committed).
// Every case checks: no NaN or Inf anywhere in the output (model, stats, decoded and relit
// images); each solver's reported discarded energy equals its residual ||M - A B||^2, and the
// Exact solver's equals the sum of the discarded squared singular values, within 1e-6 relative
// (see checkPcaEnergies for the floor); EncodeStats::pcaMse is the tiles' discarded energy over
// the value count; bundle, decoded model and relit images are bit-identical across runs and
// thread counts; the PSNR (computed here from the documented 8-bit views, and required to match
// evaluateModel's) meets the bound the case states and explains.
#include "relume/bundle.h"
#include "relume/encoder.h"
#include "relume/metrics.h"
#include "relume/relight.h"

#include "stability_util.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <memory>
#include <sstream>

using namespace relume;
using namespace relume::test;

namespace {

constexpr PcaSolver kSolvers[] = {PcaSolver::Exact, PcaSolver::Gram, PcaSolver::Randomized};
constexpr double kRelative = 1e-6;     // the tolerance on PCA energies
constexpr double kEnergyFloor = 1e-20; // of the block's energy (see checkPcaEnergies)

PcaOptions withSolver(PcaOptions o, PcaSolver s) {
    o.solver = s;
    return o;
}

EncodeSettings settingsWith(int k, double rateEigen, double rateCoeff, double rateMean,
                            int block = 16) {
    EncodeSettings s;
    s.profile = Profile::Paper;
    s.k = k;
    s.rates.eigen = rateEigen;
    s.rates.coeff = rateCoeff;
    s.rates.mean = rateMean;
    s.block = block;
    return s;
}

Result<EncodeResult> encodeWith(const DataSet& d, EncodeSettings s, int threads) {
    s.threads = threads;
    return encodeDataSet(d, s);
}

void expectFiniteVector(const std::vector<float>& v, const char* what) {
    const long at = firstNonFinite(v);
    EXPECT_EQ(at, -1) << what << "[" << at << "] is " << (at >= 0 ? v[size_t(at)] : 0.0f);
}

void expectFiniteModel(const Model& m) {
    expectFiniteVector(m.eigenYcc, "eigenYcc");
    expectFiniteVector(m.meanYcc, "meanYcc");
    expectFiniteVector(m.eigenRgb, "eigenRgb");
    expectFiniteVector(m.meanRgb, "meanRgb");
    expectFiniteVector(m.coeff, "coeff");
    EXPECT_EQ(m.coeff.size(), size_t(m.count) * m.components() * m.layout.count());
    for (int i = 0; i < m.count; ++i)
        ASSERT_TRUE(allFinite(m.reconstruct(i).data)) << "decoded image " << i;
}

void expectFiniteStats(const EncodeStats& s) {
    for (double v : {s.pcaMse, s.eigenPlaneMse, s.meanPlaneMse, s.coeffMse, s.ratio})
        EXPECT_TRUE(std::isfinite(v));
    for (double v : s.eigenPlaneRates)
        EXPECT_TRUE(std::isfinite(v));
    for (const TileStats& t : s.tiles) {
        EXPECT_TRUE(std::isfinite(t.energy) && std::isfinite(t.discarded) &&
                    std::isfinite(t.bytes));
        EXPECT_TRUE(allFinite(t.singular));
    }
    ASSERT_TRUE(s.evaluated);
    EXPECT_TRUE(std::isfinite(s.metrics.mse) && std::isfinite(s.metrics.psnr));
    for (double v : s.metrics.psnrPerImage)
        EXPECT_TRUE(std::isfinite(v));
    for (double v : s.metrics.msePerTile)
        EXPECT_TRUE(std::isfinite(v));
}

void expectSameModel(const Model& a, const Model& b, const char* what) {
    EXPECT_EQ(a.count, b.count) << what;
    EXPECT_EQ(a.k, b.k) << what;
    EXPECT_EQ(a.layout.paddedWidth, b.layout.paddedWidth) << what;
    EXPECT_EQ(a.layout.paddedHeight, b.layout.paddedHeight) << what;
    EXPECT_EQ(a.names, b.names) << what;
    EXPECT_TRUE(sameBits(a.eigenYcc, b.eigenYcc)) << what << ": eigenYcc";
    EXPECT_TRUE(sameBits(a.meanYcc, b.meanYcc)) << what << ": meanYcc";
    EXPECT_TRUE(sameBits(a.eigenRgb, b.eigenRgb)) << what << ": eigenRgb";
    EXPECT_TRUE(sameBits(a.meanRgb, b.meanRgb)) << what << ": meanRgb";
    EXPECT_TRUE(sameBits(a.coeff, b.coeff)) << what << ": coeff";
}

// Relighting at a sample, between samples, below the horizon and with two coloured lights of
// very different intensities: finite, weights a partition of unity, same bits for 1 and 2
// threads, and at a sample direction the decoded image itself.
void checkRelight(const Model& model) {
    RelightEngine engine(std::make_shared<const Model>(model));
    const auto& dirs = model.directions;
    const Eigen::Vector3d between = (dirs.front() + dirs.back()).normalized().allFinite()
                                        ? Eigen::Vector3d((dirs.front() + dirs.back()).normalized())
                                        : Eigen::Vector3d(0, 0, 1);
    std::vector<std::vector<Light>> cases = {
        {Light{dirs.front(), 1.0, {1, 1, 1}}},
        {Light{between, 1.0, {1, 1, 1}}},
        {Light{{0, 0, -1}, 1.0, {1, 1, 1}}},
        {Light{dirs.back(), 1e3, {1, 0.5, 0}}, Light{{0.3, -0.2, 0.9}, 1e-3, {0, 0.2, 1}}},
    };
    for (size_t c = 0; c < cases.size(); ++c) {
        for (const Light& l : cases[c]) {
            double sum = 0;
            for (const SampleWeight& w : engine.interpolator().weights(l.dir)) {
                // Piecewise weights are convex; the kernel interpolation's are signed.
                if (!engine.interpolator().isKernel()) {
                    EXPECT_GE(w.weight, 0.0);
                }
                EXPECT_TRUE(std::isfinite(w.weight));
                EXPECT_LT(w.sample, model.count);
                sum += w.weight;
            }
            EXPECT_NEAR(sum, 1.0, 1e-9) << "light case " << c;
        }
        const ImageF one = engine.relight(cases[c], 1);
        const ImageF two = engine.relight(cases[c], 2);
        ASSERT_EQ(one.data.size(), size_t(model.layout.width) * model.layout.height * 3);
        EXPECT_TRUE(allFinite(one.data)) << "light case " << c;
        EXPECT_TRUE(sameBits(one.data, two.data)) << "light case " << c;
    }
    // At a sample direction the relit image is that sample's decoded image (float sums in a
    // different order: 1e-5 of the largest magnitude) with the engine's float eigenimages; with
    // its 16-bit ones (the default, relume/relight.h) within 1e-3 of it.
    const bool compact = setRelightCompact(false);
    const ImageF relit = engine.relight(cases[0], 1);
    setRelightCompact(compact);
    const ImageF relit16 = engine.relight(cases[0], 1);
    const ImageF decoded = model.reconstruct(0);
    float scale = 1e-30f;
    for (float v : decoded.data)
        scale = std::max(scale, std::abs(v));
    for (size_t i = 0; i < relit.data.size(); ++i) {
        ASSERT_NEAR(relit.data[i], decoded.data[i], 1e-5f * scale) << "value " << i;
        ASSERT_NEAR(relit16.data[i], decoded.data[i], 1e-3f * scale) << "value " << i;
    }
}

struct PcaTotals {
    double encoderDiscarded = 0; // sum of the encoder's per-tile discarded energies
    double exactTail = 0;        // sum over blocks of sum_{i >= k} s_i^2 (Exact)
};

// Sum of the squared singular values from index r to kk - 1 (components computed, not kept).
double droppedEnergy(const Eigen::VectorXd& s, int r, int kk) {
    double e = 0;
    for (Eigen::Index i = std::max(r, 0); i < std::min<Eigen::Index>(kk, s.size()); ++i)
        e += s(i) * s(i);
    return e;
}

// Collects |got - want| > tolerance over many blocks into one failure naming the worst block,
// so that a systematic error reads as one message, not one per block.
class Mismatches {
public:
    explicit Mismatches(std::string what) : what_(std::move(what)) {}
    void check(double got, double want, double tolerance, const std::string& where) {
        const double over = std::abs(got - want) - tolerance;
        if (!(over <= 0)) { // also NaN
            ++count_;
            if (!(over <= worst_)) {
                worst_ = over;
                std::ostringstream o;
                o.precision(17);
                o << where << ": " << got << " vs " << want << " (tolerance " << tolerance << ")";
                text_ = o.str();
            }
        }
        ++checked_;
    }
    ~Mismatches() {
        EXPECT_EQ(count_, 0) << what_ << ": " << count_ << " of " << checked_ << " differ; worst "
                             << text_;
    }

private:
    std::string what_, text_;
    int count_ = 0, checked_ = 0;
    double worst_ = 0;
};

// Rebuilds every block's data matrix and checks, for every solver, the reported discarded
// energy against the residual ||M - A B||^2 measured on the matrix, and for Exact against the
// sum of the discarded squared singular values; then the encoder's tile figures against a PCA
// of the rebuilt matrix. The floor (1e-20 of the block's energy) is far below what
// ||M||^2 - sum s_i^2 can resolve (~1e-16): a stiff block whose discarded part is a tiny
// fraction of its energy must still be reported to 1e-6.
PcaTotals checkPcaEnergies(const DataSet& d, const EncodeSettings& s, const EncodeStats& stats) {
    const int block = stats.block.block; // the block coded (auto's choice)
    const BlockLayout L(d.stack.width, d.stack.height, block);
    const int B2 = block * block;
    const bool mixed = s.color == ColorMode::Mixed;
    PcaTotals totals;
    EXPECT_EQ(stats.tiles.size(), size_t(L.count()));
    Mismatches nonFinite("PCA factors or energies that are not finite");
    Mismatches residuals[3] = {Mismatches("exact: discarded energy vs ||M - A B||^2"),
                               Mismatches("gram: discarded energy vs ||M - A B||^2"),
                               Mismatches("randomized: discarded energy vs ||M - A B||^2")};
    Mismatches tails("exact: discarded energy vs sum of the discarded s_i^2");
    Mismatches energies("encoder tile energy vs ||M||^2 of the rebuilt block");
    Mismatches tiles("encoder tile discarded energy vs that of the components it keeps");
    // Long layouts (4096 x 8: 256 blocks) are sampled: every stride-th block, 32 in all.
    const int stride = std::max(1, L.count() / 32);
    for (int b = 0; b < L.count() && size_t(b) < stats.tiles.size(); ++b) {
        const TileStats& tile = stats.tiles[size_t(b)];
        totals.encoderDiscarded += tile.discarded;
        if (b % stride != 0)
            continue;
        const Eigen::MatrixXd M = blockMatrix(d.stack, L, b);
        double tileDiscarded = 0, tileEnergy = 0;
        for (int g = 0; g < (mixed ? 1 : 3); ++g) {
            const Eigen::MatrixXd Mg = mixed ? M : Eigen::MatrixXd(M.middleCols(g * B2, B2));
            const std::string where = "block " + std::to_string(b) + " group " + std::to_string(g);
            double tail = 0;
            for (PcaSolver solver : kSolvers) {
                const PcaResult r = computePca(Mg, s.k, withSolver(s.pca, solver));
                const bool finite = r.A.allFinite() && r.B.allFinite() && r.singular.allFinite() &&
                                    std::isfinite(r.discardedEnergy) &&
                                    std::isfinite(r.totalEnergy);
                nonFinite.check(finite ? 0 : 1, 0, 0, where + " " + pcaSolverName(solver));
                if (!finite)
                    continue;
                const double floor = kEnergyFloor * r.totalEnergy;
                const double residual = reconstructionError(Mg, r);
                residuals[int(solver)].check(r.discardedEnergy, residual,
                                             kRelative * residual + floor,
                                             where + " of energy " + std::to_string(r.totalEnergy));
                if (solver == PcaSolver::Exact) {
                    // k' = 0 keeps nothing: the whole energy is discarded.
                    tail =
                        r.A.cols() == 0 ? r.totalEnergy : tailEnergy(r.singular, int(r.A.cols()));
                    tails.check(r.discardedEnergy, tail, kRelative * tail + floor,
                                where + " of energy " + std::to_string(r.totalEnergy));
                }
                if (solver == s.pca.solver) {
                    // The encoder's PCA. Its tile keeps the first tile.rank components (k' for
                    // a fixed rank); those computed but not kept add to the discarded energy.
                    const int rank = mixed ? tile.rank : int(r.A.cols());
                    tileDiscarded +=
                        r.discardedEnergy + droppedEnergy(r.singular, rank, int(r.A.cols()));
                    tileEnergy += r.totalEnergy;
                }
            }
            totals.exactTail += tail;
        }
        // The rebuilt matrix is the encoder's: same energies (1e-12: summation order only).
        const std::string where = "tile " + std::to_string(b) + " (keeps " +
                                  std::to_string(tile.rank) + " of k = " + std::to_string(s.k) +
                                  ")";
        energies.check(tile.energy, tileEnergy, 1e-12 * tileEnergy, where);
        tiles.check(tile.discarded, tileDiscarded,
                    kRelative * tileDiscarded + kEnergyFloor * tileEnergy, where);
    }
    const double values = double(d.count()) * L.paddedWidth * L.paddedHeight * 3;
    EXPECT_NEAR(stats.pcaMse * values, totals.encoderDiscarded,
                kRelative * totals.encoderDiscarded);
    return totals;
}

// PSNR as a person sees it, computed here from the documented 8-bit views: the input through
// ImageStack::display8, the output with the same view (8-bit input: its own transfer; 16-bit
// and float input: sRGB of the linear radiance, as display8 defines it).
double viewPsnr(const DataSet& d, const Model& m) {
    const ImageStack& st = d.stack;
    const Transfer view = st.format == SampleFormat::UInt8 ? st.transfer : Transfer::SRGB;
    double sse = 0;
    for (int i = 0; i < st.count; ++i) {
        const std::vector<uint8_t> ref = st.display8(i);
        const std::vector<uint8_t> got = toDisplay8(m.reconstruct(i), view);
        for (size_t k = 0; k < ref.size(); ++k) {
            const double e = double(ref[k]) - double(got[k]);
            sse += e * e;
        }
    }
    return psnrFromMse(sse / (double(st.count) * st.width * st.height * 3));
}

// Every property of the issue on one data set: encoded with 1 and 2 threads (two runs), both
// bundles and decodes compared bit for bit. Returns the single-thread result; its PSNR figure
// is replaced by the one computed here when evaluateModel disagrees (reported as a failure).
// The rd profile on the same case (mixed colour only): deterministic across thread counts, the
// decoder mirrors the encoder, everything finite, relighting sane, and at quality 56 the PSNR
// within the case's bound or kRdFloor, whichever is lower.
constexpr double kRdQuality = 56.0, kRdFloor = 45.0;
void checkRd(const char* name, const DataSet& d, const EncodeSettings& given, double minPsnr) {
    if (given.color != ColorMode::Mixed)
        return;
    const std::string trace = std::string(name) + " (rd)";
    SCOPED_TRACE(trace);
    EncodeSettings s = given;
    s.profile = Profile::Rd;
    s.quality = kRdQuality;
    auto r1 = encodeWith(d, s, 1);
    ASSERT_TRUE(r1.isOk()) << r1.status().message();
    EncodeSettings noEvaluation = s;
    noEvaluation.evaluate = false;
    auto r2 = encodeWith(d, noEvaluation, 2);
    ASSERT_TRUE(r2.isOk()) << r2.status().message();
    EXPECT_EQ(r1->bundle, r2->bundle) << "bundle differs between runs with 1 and 2 threads";
    auto dec1 = decodeBundle(r1->bundle, 1);
    auto dec2 = decodeBundle(r1->bundle, 2);
    ASSERT_TRUE(dec1.isOk() && dec2.isOk());
    expectSameModel(r1->model, *dec1, "encoder vs decoder (1 thread)");
    expectSameModel(*dec1, *dec2, "decoder 1 vs 2 threads");
    expectFiniteModel(r1->model);
    checkRelight(r1->model);
    const double psnr = viewPsnr(d, r1->model);
    EXPECT_NEAR(r1->stats.metrics.psnr, psnr, 1e-9);
    EXPECT_GE(psnr, std::min(minPsnr, kRdFloor));
    std::printf(
        "[stability] %-28s %4dx%-4d m=%-3d rd q%.0f PSNR %6.2f dB (bound %4.1f), %zu bytes\n",
        trace.c_str(), d.stack.width, d.stack.height, d.count(), kRdQuality, psnr,
        std::min(minPsnr, kRdFloor), r1->bundle.size());
}

// The cases were set for the method as published (its rates and k 9 unless a case says): each
// runs under the paper profile with every check below, and under the rd profile (checkRd).
EncodeResult checkAll(const char* name, const DataSet& d, const EncodeSettings& given,
                      double minPsnr) {
    checkRd(name, d, given, minPsnr);
    SCOPED_TRACE(name);
    EncodeSettings s = given;
    if (s.profile == Profile::Rd) {
        s.profile = Profile::Paper;
        if (s.k == EncodeSettings{}.k)
            s.k = 9;
    }
    auto r1 = encodeWith(d, s, 1);
    EXPECT_TRUE(r1.isOk()) << r1.status().message();
    if (!r1)
        return {};
    EncodeSettings noEvaluation = s; // the figures of the second run come from the same bytes
    noEvaluation.evaluate = false;
    auto r2 = encodeWith(d, noEvaluation, 2);
    EXPECT_TRUE(r2.isOk()) << r2.status().message();
    if (!r2)
        return {};
    EXPECT_EQ(r1->bundle, r2->bundle) << "bundle differs between runs with 1 and 2 threads";
    EXPECT_EQ(r1->stats.pcaMse, r2->stats.pcaMse);

    auto dec1 = decodeBundle(r1->bundle, 1);
    auto dec2 = decodeBundle(r1->bundle, 2);
    EXPECT_TRUE(dec1.isOk() && dec2.isOk());
    if (dec1 && dec2) {
        expectSameModel(r1->model, *dec1, "encoder vs decoder (1 thread)");
        expectSameModel(*dec1, *dec2, "decoder 1 vs 2 threads");
    }
    expectFiniteModel(r1->model);
    expectFiniteStats(r1->stats);
    checkRelight(r1->model);
    const PcaTotals t = checkPcaEnergies(d, s, r1->stats);
    const double psnr = viewPsnr(d, r1->model);
    EXPECT_NEAR(r1->stats.metrics.psnr, psnr, 1e-9)
        << "evaluateModel's 8-bit view of the output is not display8's view of the input";
    EXPECT_GE(psnr, minPsnr);
    std::printf("[stability] %-28s %4dx%-4d m=%-3d k=%-2d PSNR %6.2f dB (bound %4.1f, "
                "evaluateModel %6.2f) pcaMse %.3g, exact tail %.3g, %zu bytes\n",
                name, d.stack.width, d.stack.height, d.count(), s.k, psnr, minPsnr,
                r1->stats.metrics.psnr, r1->stats.pcaMse, t.exactTail, r1->bundle.size());
    r1->stats.metrics.psnr = psnr;
    return std::move(*r1);
}

// Stored u8 sRGB value of the Lambertian scene under direction l.
double lambertU8(int x, int y, int c, int w, int h, const Eigen::Vector3d& l) {
    return 255.0 * linearToSrgb(float(lambert(x, y, c, w, h, l)));
}

} // namespace

// --- Degenerate stacks ---------------------------------------------------------------------

TEST(Stability, IdenticalImagesAreTheMeanOnly) {
    // Rank 1 before mean removal, 0 after: every PCA is of a zero matrix, so every coefficient
    // and eigenimage is exactly 0 and the PSNR is that of the mean image alone; at 6 bits (Y at
    // 9) a smooth 8-bit image comes back within about one code value: > 50 dB (measured 71.6).
    const auto dirs = spiralDirections(8);
    const DataSet d =
        makeSet(40, 24, dirs, SampleFormat::UInt8, Transfer::SRGB,
                [&](int, int x, int y, int c) { return lambertU8(x, y, c, 40, 24, dirs[0]); });
    const EncodeResult r = checkAll("identical images", d, settingsWith(9, 3, 4, 6), 50.0);
    for (const TileStats& t : r.stats.tiles) {
        EXPECT_EQ(t.energy, 0.0);
        EXPECT_EQ(t.discarded, 0.0);
    }
    for (float v : r.model.coeff)
        ASSERT_EQ(v, 0.0f);
    for (float v : r.model.eigenYcc)
        ASSERT_EQ(v, 0.0f);
}

TEST(Stability, TwoImagesAndOneImage) {
    // Two images: after mean removal the rows are +-half their difference, rank 1; k = 9 keeps
    // it whole, so the error is quantisation only: > 45 dB at R_B 5, R_A 8, mean 6 (measured
    // 51.8).
    const auto two = spiralDirections(2);
    const DataSet d2 =
        makeSet(32, 32, two, SampleFormat::UInt8, Transfer::SRGB, [&](int i, int x, int y, int c) {
            return lambertU8(x, y, c, 32, 32, two[size_t(i)]);
        });
    const EncodeResult r2 = checkAll("two images", d2, settingsWith(9, 5, 8, 6), 45.0);
    for (const TileStats& t : r2.stats.tiles)
        for (size_t j = 1; j < t.singular.size(); ++j)
            EXPECT_EQ(t.singular[j], 0.0f) << "rank 1 after the mean";
    // One image (k = 9 > m = 1): the mean is the image; as for identical images (66.2).
    const auto one = spiralDirections(1);
    const DataSet d1 =
        makeSet(32, 32, one, SampleFormat::UInt8, Transfer::SRGB,
                [&](int, int x, int y, int c) { return lambertU8(x, y, c, 32, 32, one[0]); });
    const EncodeResult r1 = checkAll("one image", d1, settingsWith(9, 3, 4, 6), 50.0);
    EXPECT_EQ(r1.model.count, 1);
    EXPECT_EQ(r1.stats.pcaMse, 0.0);
}

TEST(Stability, ImagesThatDifferBy1e6) {
    // Float linear images equal but for +-1e-6 (16 float ulps at 0.5): invisible in 8 bits, so
    // the PSNR is that of the mean (as for identical images; the sRGB view of linear floats
    // magnifies the dark end: measured 55.4), while every block's PCA runs on a matrix whose
    // entries are 1e-6 wide and carry float rounding of the colour transform.
    const auto dirs = spiralDirections(10);
    const DataSet d = makeSet(32, 16, dirs, SampleFormat::Float, Transfer::Linear,
                              [&](int i, int x, int y, int c) {
                                  return lambert(x, y, c, 32, 16, dirs[0]) +
                                         1e-6 * std::sin(0.7 * i + 0.3 * x - 0.2 * y + c);
                              });
    const EncodeResult r = checkAll("differ by 1e-6", d, settingsWith(9, 3, 4, 6), 50.0);
    EXPECT_LT(r.stats.pcaMse, 1e-11);
}

TEST(Stability, AllBlackAllWhiteAndSaturated) {
    // Constant stacks: zero PCA everywhere and a constant mean, which the plane coder keeps
    // exactly; black, white and saturated (linear 1e4, displayed 255) all come back as the
    // same 8-bit values: 99 dB, the cap for zero error.
    const auto dirs = spiralDirections(5);
    struct Case {
        const char* name;
        SampleFormat format;
        Transfer transfer;
        double value;
    } cases[] = {
        {"black u8", SampleFormat::UInt8, Transfer::SRGB, 0},
        {"white u8", SampleFormat::UInt8, Transfer::SRGB, 255},
        {"white u16", SampleFormat::UInt16, Transfer::SRGB, 65535},
        {"black float", SampleFormat::Float, Transfer::Linear, 0},
        {"saturated float 1e4", SampleFormat::Float, Transfer::Linear, 1e4},
    };
    for (const Case& c : cases) {
        const DataSet d = makeSet(24, 20, dirs, c.format, c.transfer,
                                  [&](int, int, int, int) { return c.value; });
        const EncodeResult r = checkAll(c.name, d, EncodeSettings{}, 99.0);
        EXPECT_EQ(r.stats.pcaMse, 0.0) << c.name;
        EXPECT_EQ(r.stats.metrics.psnr, 99.0) << c.name;
    }
}

TEST(Stability, OneBrightPixelInDarkness) {
    // Black images but pixel (9, 20), lit as n.l: one tile of four has energy and its data
    // matrix has rank 1 (one pixel, grey). Every plane is zero but for one pixel, so each DCT
    // source holds two distinct values (0 and the spike's) and Lloyd-Max keeps them exactly;
    // the eigenimage and mean are then exact, the coefficients scale a spike, and the dark
    // pixels stay exactly 0: > 60 dB. (With the codebook levels rounded to 1/16 octave of
    // their gap, "0" moves by 2% of the spike's coefficient in every 8x8 block of the plane.)
    const auto dirs = spiralDirections(12);
    auto spike = [&](double peak) {
        return [&, peak](int i, int x, int y, int) {
            return (x == 9 && y == 20) ? peak * (0.2 + 0.8 * dirs[size_t(i)].z()) : 0.0;
        };
    };
    const DataSet u8 = makeSet(32, 32, dirs, SampleFormat::UInt8, Transfer::SRGB, spike(255));
    const EncodeResult r = checkAll("bright pixel u8", u8, EncodeSettings{}, 60.0);
    for (int b = 0; b < 4; ++b) {
        if (b != 2) { // (9, 20) lies in tile (0, 1)
            EXPECT_EQ(r.stats.tiles[size_t(b)].energy, 0.0) << "tile " << b;
        }
    }
    EncodeSettings sep;
    sep.color = ColorMode::Separated;
    checkAll("bright pixel u8 separated", u8, sep, 60.0);
    // HDR: a 1e4 spike on black. Displayed, it is 255 and everything else 0, which needs the
    // dark pixels below linear 1.5e-4 (code 0.5) next to a 1e4 value: the same exactness.
    const DataSet hdr = makeSet(32, 32, dirs, SampleFormat::Float, Transfer::Linear, spike(1e4));
    checkAll("bright pixel 1e4 float", hdr, EncodeSettings{}, 60.0);
}

// --- File formats and values ---------------------------------------------------------------

TEST(Stability, HdrExrSpanningTenToTheMinus4To4) {
    // Radiance = Lambertian shading x 10^(8u - 4) across the width: 1e-4 .. 1e4, written as
    // float EXR and read back through loadDataSet (linear, every value exact). On the display
    // only 1e-3 .. 1 is visible (3/8 of the width); above 1 is 255, below is 0. The codec
    // quantises linear radiance, so each source's levels cover 1e8 and the visible dark end
    // gets few of them: at the default rates the bound is low (> 12 dB; measured 15 with the
    // manual split, 22 with the balanced one, which gives the mean more bits), and it
    // must rise with the rate as for any data (> 28 dB at 6 bits, > 40 dB at 10 bits). A
    // rate-independent cap would mean the levels themselves are stored too coarsely.
    const int w = 64, h = 16;
    const auto dirs = gridDirections(3, 4);
    const DataSet mem =
        makeSet(w, h, dirs, SampleFormat::Float, Transfer::Linear, [&](int i, int x, int y, int c) {
            return lambert(x, y, c, w, h, dirs[size_t(i)]) *
                   std::pow(10.0, 8.0 * (x + 0.5) / w - 4.0);
        });
    TempDir dir("hdr");
    std::string error;
    const std::string lp = writeDataSet(mem, dir, error);
    ASSERT_TRUE(error.empty()) << error;
    auto loaded = loadDataSet(lp);
    ASSERT_TRUE(loaded.isOk()) << loaded.status().message();
    EXPECT_EQ(loaded->stack.format, SampleFormat::Float);
    EXPECT_EQ(loaded->stack.transfer, Transfer::Linear);
    ASSERT_TRUE(sameBits(loaded->stack.f32, mem.stack.f32)) << "EXR round trip is not exact";
    EXPECT_TRUE(loaded->grid.isGrid);
    checkAll("HDR EXR 1e-4..1e4", *loaded, EncodeSettings{}, 12.0);
    for (const auto& [rate, bound] : {std::pair{6.0, 28.0}, std::pair{10.0, 40.0}}) {
        auto r = encodeDataSet(*loaded, settingsWith(9, rate, rate + 1, rate));
        ASSERT_TRUE(r.isOk()) << r.status().message();
        expectFiniteModel(r->model);
        const double psnr = viewPsnr(*loaded, r->model);
        std::printf("[stability] HDR EXR at %.0f bits: %.2f dB\n", rate, psnr);
        EXPECT_GT(psnr, bound) << "rate " << rate;
    }
}

TEST(Stability, SixteenBitPng) {
    // 16-bit sRGB PNGs through loadDataSet: values exact, and the codec sees 65536 levels;
    // PSNR is measured on the 8-bit view. The scene is shadow-free Lambertian (rank 3 in
    // linear light, which k = 9 keeps whole) and smooth, so the defaults give > 40 dB
    // (measured 49.9).
    const int w = 32, h = 32;
    const auto dirs = gridDirections(3, 5);
    const DataSet mem =
        makeSet(w, h, dirs, SampleFormat::UInt16, Transfer::SRGB, [&](int i, int x, int y, int c) {
            return 65535.0 * linearToSrgb(float(lambert(x, y, c, w, h, dirs[size_t(i)])));
        });
    TempDir dir("u16");
    std::string error;
    const std::string lp = writeDataSet(mem, dir, error);
    ASSERT_TRUE(error.empty()) << error;
    auto loaded = loadDataSet(lp);
    ASSERT_TRUE(loaded.isOk()) << loaded.status().message();
    EXPECT_EQ(loaded->stack.format, SampleFormat::UInt16);
    EXPECT_EQ(loaded->stack.transfer, Transfer::SRGB);
    EXPECT_EQ(loaded->stack.u16, mem.stack.u16);
    checkAll("16-bit PNG", *loaded, EncodeSettings{}, 40.0);
}

TEST(Stability, DenormalValues) {
    // Subnormal floats (1e-45 .. 1e-39) through EXR. Alone they display as 0, so 99 dB; added
    // to a visible scene they change nothing visible: PSNR of the scene alone (> 40 dB as for
    // the 16-bit scene; measured 50.7), within 0.05 dB.
    const int w = 24, h = 24;
    const auto dirs = spiralDirections(6);
    auto tiny = [](int i, int x, int y, int c) {
        return double(std::ldexp(1.0f, -149 + (i * 7 + x * 3 + y * 5 + c) % 20));
    };
    const DataSet mem = makeSet(w, h, dirs, SampleFormat::Float, Transfer::Linear, tiny);
    ASSERT_TRUE(std::fpclassify(mem.stack.f32[0]) == FP_SUBNORMAL);
    TempDir dir("denormal");
    std::string error;
    const std::string lp = writeDataSet(mem, dir, error);
    ASSERT_TRUE(error.empty()) << error;
    auto loaded = loadDataSet(lp);
    ASSERT_TRUE(loaded.isOk()) << loaded.status().message();
    ASSERT_TRUE(sameBits(loaded->stack.f32, mem.stack.f32)) << "EXR lost the subnormals";
    const auto t0 = std::chrono::steady_clock::now();
    checkAll("denormal only", *loaded, EncodeSettings{}, 99.0);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_LT(seconds, 5.0) << "subnormal arithmetic must not stall the encoder";

    auto scene = [&](int i, int x, int y, int c) {
        return lambert(x, y, c, w, h, dirs[size_t(i)]);
    };
    const DataSet clean = makeSet(w, h, dirs, SampleFormat::Float, Transfer::Linear, scene);
    const DataSet noisy =
        makeSet(w, h, dirs, SampleFormat::Float, Transfer::Linear,
                [&](int i, int x, int y, int c) { return scene(i, x, y, c) + tiny(i, x, y, c); });
    const double a = checkAll("scene", clean, EncodeSettings{}, 40.0).stats.metrics.psnr;
    const double b =
        checkAll("scene + denormals", noisy, EncodeSettings{}, 40.0).stats.metrics.psnr;
    EXPECT_NEAR(a, b, 0.05);
}

TEST(Stability, NanOrInfInAnExrNamesTheFileAndPixel) {
    const auto dirs = spiralDirections(4);
    struct Case {
        float bad;
        const char* word;
    } cases[] = {{NAN, "NaN"}, {INFINITY, "infinite"}, {-INFINITY, "infinite"}};
    for (const Case& c : cases) {
        DataSet d = makeSet(9, 7, dirs, SampleFormat::Float, Transfer::Linear,
                            [](int, int x, int y, int) { return 0.1 * (x + y); });
        d.stack.f32Image(2)[(size_t(5) * 9 + 6) * 3 + 1] = c.bad; // image 2, (6, 5), green
        TempDir dir("nan");
        std::string error;
        const std::string lp = writeDataSet(d, dir, error);
        ASSERT_TRUE(error.empty()) << error;
        auto loaded = loadDataSet(lp);
        ASSERT_FALSE(loaded.isOk()) << c.word;
        const std::string& msg = loaded.status().message();
        EXPECT_EQ(loaded.status().code(), ErrorCode::BadInput);
        EXPECT_NE(msg.find("img_2.exr"), std::string::npos) << msg;
        EXPECT_NE(msg.find("(6, 5)"), std::string::npos) << msg;
        EXPECT_NE(msg.find("channel 1"), std::string::npos) << msg;
        EXPECT_NE(msg.find(c.word), std::string::npos) << msg;
    }
}

TEST(Stability, NanOrInfInAnInMemoryStackIsRejected) {
    // A stack filled in memory skips loadDataSet's check: the encoder must still refuse it
    // (no bundle of NaN, no silent zero) and say which image and pixel.
    const auto dirs = spiralDirections(4);
    for (Transfer t : {Transfer::Linear, Transfer::SRGB})
        for (float bad : {NAN, INFINITY}) {
            DataSet d = makeSet(9, 7, dirs, SampleFormat::Float, t,
                                [](int, int x, int y, int) { return 0.05 * (x + y); });
            d.stack.f32Image(1)[(size_t(3) * 9 + 4) * 3 + 0] = bad; // image 1, (4, 3), red
            auto r = encodeDataSet(d, EncodeSettings{});
            SCOPED_TRACE(std::string(t == Transfer::SRGB ? "sRGB" : "linear") + " " +
                         (std::isnan(bad) ? "NaN" : "Inf"));
            EXPECT_FALSE(r.isOk()) << "a non-finite input value was encoded";
            if (r.isOk())
                continue;
            const std::string& msg = r.status().message();
            EXPECT_NE(msg.find("img_1.exr"), std::string::npos) << msg;
            EXPECT_NE(msg.find("(4, 3)"), std::string::npos) << msg;
        }
}

// --- Sizes and shapes ----------------------------------------------------------------------

TEST(Stability, ExtremeImageSizes) {
    // Sizes smaller than one block, or one block thin and 256 blocks long (k = 4 there: all
    // components of 5 images, 12 eigenimage planes instead of 27, to keep the test fast). Padded
    // blocks repeat edge pixels (a 1x1 image is one constant block per image: lossless but for the
    // coefficients, > 60 dB); the rest is the smooth shadow-free scene: > 40 dB at the
    // defaults, as at 32x32 (measured 50-53 dB).
    struct Size {
        int w, h;
        double bound;
    } sizes[] = {{1, 1, 60.0}, {7, 5, 40.0}, {17, 33, 40.0}, {4096, 8, 40.0}, {8, 4096, 40.0}};
    const auto dirs = spiralDirections(5);
    for (const Size& s : sizes) {
        const DataSet d = makeSet(s.w, s.h, dirs, SampleFormat::UInt8, Transfer::SRGB,
                                  [&](int i, int x, int y, int c) {
                                      return lambertU8(x % 64, y % 64, c, 64, 64, dirs[size_t(i)]);
                                  });
        const std::string name = std::to_string(s.w) + "x" + std::to_string(s.h);
        EncodeSettings settings;
        if (s.w * s.h > 4096)
            settings.k = 4;
        const EncodeResult r = checkAll(name.c_str(), d, settings, s.bound);
        EXPECT_EQ(r.model.layout.width, s.w);
        EXPECT_EQ(r.model.layout.height, s.h);
    }
}

TEST(Stability, MoreLightsThanBlockValuesAndFarFewer) {
    // m = 200 lights on 8x8 blocks (n = 192 < m: Gram factors M^T M, the randomized sketch is
    // capped at n): 8-bit rounding makes the matrix full rank, k = 9 keeps the Lambertian
    // part (rank 3 in linear light) and drops the rounding noise: > 35 dB (measured 40.2).
    const auto many = spiralDirections(200);
    const DataSet d =
        makeSet(8, 8, many, SampleFormat::UInt8, Transfer::SRGB, [&](int i, int x, int y, int c) {
            return lambertU8(x, y, c, 8, 8, many[size_t(i)]);
        });
    checkAll("200 lights, 8x8 blocks", d, settingsWith(9, 3, 4, 3, 8), 35.0);
    // m = 3 on 32x32 blocks (n = 3072): k = 9 > m keeps everything (rank 2 after the mean),
    // so only quantisation is left: > 40 dB (measured 54.4).
    const auto few = spiralDirections(3);
    const DataSet f =
        makeSet(64, 64, few, SampleFormat::UInt8, Transfer::SRGB, [&](int i, int x, int y, int c) {
            return lambertU8(x, y, c, 64, 64, few[size_t(i)]);
        });
    checkAll("3 lights, 32x32 blocks", f, settingsWith(9, 3, 4, 3, 32), 40.0);
}

TEST(Stability, KLargerThanTheNumberOfImages) {
    // k = 20 > m = 5: k' = 5 components, the last beyond the rank (4 after the mean) exactly 0;
    // no PCA error at all, so high rates reach > 45 dB (measured 54.2). k = 0 is the mean
    // only: each image is replaced by the mean of five differently lit ones (> 12 dB,
    // measured 15.1).
    const auto dirs = spiralDirections(5);
    const DataSet d =
        makeSet(32, 32, dirs, SampleFormat::UInt8, Transfer::SRGB, [&](int i, int x, int y, int c) {
            return lambertU8(x, y, c, 32, 32, dirs[size_t(i)]);
        });
    const EncodeResult r = checkAll("k 20, m 5", d, settingsWith(20, 6, 8, 6), 45.0);
    EXPECT_EQ(r.model.k, 20);
    for (const TileStats& t : r.stats.tiles)
        EXPECT_LE(t.discarded, 1e-12 * t.energy);
    const EncodeResult z = checkAll("k 0", d, settingsWith(0, 3, 4, 6), 12.0);
    EXPECT_EQ(z.model.components(), 0);
}

// --- Light directions ----------------------------------------------------------------------

TEST(Stability, NearlyCoincidentDirections) {
    // Directions 1e-6, 1e-10 and 1e-14 rad from sample 0, and an exact repeat: the images are
    // (near) duplicates of sample 0, the triangulation must not produce NaN weights near them;
    // the stack is the smooth scene: > 40 dB (measured 48.9).
    auto dirs = spiralDirections(10);
    const Eigen::Vector3d d0 = dirs[0];
    const Eigen::Vector3d side = d0.unitOrthogonal();
    for (double eps : {1e-6, 1e-10, 1e-14})
        dirs.push_back((d0 + eps * side).normalized());
    dirs.push_back(d0);
    const DataSet d =
        makeSet(32, 16, dirs, SampleFormat::UInt8, Transfer::SRGB, [&](int i, int x, int y, int c) {
            return lambertU8(x, y, c, 32, 16, dirs[size_t(i)]);
        });
    EXPECT_FALSE(d.grid.isGrid);
    const EncodeResult r = checkAll("nearly coincident", d, EncodeSettings{}, 40.0);
    RelightEngine engine(std::make_shared<const Model>(r.model));
    for (double eps : {0.0, 1e-12, 1e-8, 1e-5, 1e-3}) {
        const Eigen::Vector3d q = (d0 - eps * side).normalized();
        double sum = 0;
        for (const SampleWeight& w : engine.interpolator().weights(q))
            sum += w.weight;
        EXPECT_NEAR(sum, 1.0, 1e-9);
        const Light l{q, 1.0, {1, 1, 1}};
        EXPECT_TRUE(allFinite(engine.relight(std::span<const Light>(&l, 1), 1).data));
    }
}

TEST(Stability, GridWithOneMissingSample) {
    // A 4 x 6 grid less one sample is scattered: the missing direction is interpolated from
    // its neighbours in the triangulation. The Lambertian scene is smooth in the light, so the
    // relit image there is close to the true one: > 30 dB on the 8-bit view (measured 35.9);
    // the stack itself, smooth and shadow-free, encodes at > 40 dB (measured 48.7).
    const int w = 32, h = 32;
    auto dirs = gridDirections(4, 6);
    const Eigen::Vector3d missing = dirs[2 * 6 + 3];
    dirs.erase(dirs.begin() + 2 * 6 + 3);
    const DataSet d =
        makeSet(w, h, dirs, SampleFormat::UInt8, Transfer::SRGB, [&](int i, int x, int y, int c) {
            return lambertU8(x, y, c, w, h, dirs[size_t(i)]);
        });
    EXPECT_FALSE(d.grid.isGrid);
    const EncodeResult r = checkAll("grid less one", d, EncodeSettings{}, 40.0);
    RelightEngine engine(std::make_shared<const Model>(r.model));
    const Light l{missing, 1.0, {1, 1, 1}};
    const ImageF relit = engine.relight(std::span<const Light>(&l, 1), 1);
    ASSERT_TRUE(allFinite(relit.data));
    const std::vector<uint8_t> got = toDisplay8(relit, Transfer::SRGB);
    double sse = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) {
                const double want = std::round(lambertU8(x, y, c, w, h, missing));
                const double e = want - got[(size_t(y) * w + x) * 3 + size_t(c)];
                sse += e * e;
            }
    const double psnr = psnrFromMse(sse / (w * h * 3.0));
    std::printf("[stability] relit at the missing grid sample: %.2f dB\n", psnr);
    EXPECT_GT(psnr, 30.0);
}

TEST(Stability, LightsOnOneSideOnly) {
    // Every light has x > 0; a light from the other side lies outside the hull and takes the
    // nearest boundary point: a convex combination of decoded samples, so every relit value
    // lies within the per-value range of the decoded images (1e-5 for float sums). The stack
    // is the smooth scene: > 40 dB (measured 50.7).
    std::vector<Eigen::Vector3d> dirs;
    for (int t = 0; t < 3; ++t)
        for (int f = 0; f < 4; ++f)
            dirs.push_back(anglesToDirection(0.5 + 0.3 * t, -1.0 + 2.0 * f / 3));
    for (const auto& v : dirs)
        ASSERT_GT(v.x(), 0.2);
    const DataSet d =
        makeSet(32, 16, dirs, SampleFormat::UInt8, Transfer::SRGB, [&](int i, int x, int y, int c) {
            return lambertU8(x, y, c, 32, 16, dirs[size_t(i)]);
        });
    const EncodeResult r = checkAll("lights on one side", d, EncodeSettings{}, 40.0);
    const Model& m = r.model;
    std::vector<float> lo(size_t(32) * 16 * 3, INFINITY), hi(lo.size(), -INFINITY);
    for (int i = 0; i < m.count; ++i) {
        const ImageF img = m.reconstruct(i);
        for (size_t k = 0; k < lo.size(); ++k) {
            lo[k] = std::min(lo[k], img.data[k]);
            hi[k] = std::max(hi[k], img.data[k]);
        }
    }
    RelightEngine engine(std::make_shared<const Model>(m));
    for (const Eigen::Vector3d& q : {Eigen::Vector3d(-1, 0, 0.2), Eigen::Vector3d(-0.3, 0.9, 0.3),
                                     Eigen::Vector3d(0, 0, -1)}) {
        const Light l{q.normalized(), 1.0, {1, 1, 1}};
        const ImageF relit = engine.relight(std::span<const Light>(&l, 1), 1);
        // The kernel interpolation (when chosen) extrapolates a little beyond the hull with a
        // bounded gain: within 10% of the brightest value.
        const float top = *std::max_element(hi.begin(), hi.end());
        const float tol = engine.interpolator().isKernel() ? 0.1f * top + 1e-5f : 1e-5f;
        for (size_t k = 0; k < lo.size(); ++k) {
            ASSERT_GE(relit.data[k], lo[k] - tol) << k;
            ASSERT_LE(relit.data[k], hi[k] + tol) << k;
        }
    }
}

// --- Solvers on the ill-conditioned cases --------------------------------------------------

double cpuSeconds() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

TEST(Stability, SolversOnIllConditionedCases) {
    // Per case and solver, on every block of the stack (k = 9): CPU time of computePca (best of
    // 3), the PCA error measured as ||M - A B||^2 against Exact's (the optimum), the largest
    // relative gap between the reported discarded energy and that error, and the PSNR of a
    // default encode with the solver. The default solver must stay within 1e-3 of the optimal
    // error and lose < 0.05 dB against Exact.
    const int w = 64, h = 32;
    const auto dirs = spiralDirections(16);
    struct Case {
        std::string name;
        DataSet data;
    };
    std::vector<Case> cases;
    cases.push_back({"differ by 1e-6", makeSet(w, h, dirs, SampleFormat::Float, Transfer::Linear,
                                               [&](int i, int x, int y, int c) {
                                                   return lambert(x, y, c, w, h, dirs[0]) +
                                                          1e-6 * std::sin(0.7 * i + 0.3 * x -
                                                                          0.2 * y + c);
                                               })});
    cases.push_back({"1e4 pixel on 1e-3 texture",
                     makeSet(w, h, dirs, SampleFormat::Float, Transfer::Linear,
                             [&](int i, int x, int y, int c) {
                                 const double l = lambert(x, y, c, w, h, dirs[size_t(i)]);
                                 return (x % 16 == 9 && y % 16 == 4) ? 1e4 * l : 1e-3 * l;
                             })});
    cases.push_back({"HDR 1e-4..1e4", makeSet(w, h, dirs, SampleFormat::Float, Transfer::Linear,
                                              [&](int i, int x, int y, int c) {
                                                  return lambert(x, y, c, w, h, dirs[size_t(i)]) *
                                                         std::pow(10.0, 8.0 * (x + 0.5) / w - 4.0 +
                                                                            0.1 * y);
                                              })});
    std::printf("[stability] %-26s %-10s %8s %11s %11s %11s %8s\n", "case", "solver", "cpu ms",
                "error", "excess/opt", "|rep-err|", "PSNR dB");
    for (const Case& c : cases) {
        const BlockLayout L(w, h, 16);
        std::vector<Eigen::MatrixXd> blocks;
        for (int b = 0; b < L.count(); ++b)
            blocks.push_back(blockMatrix(c.data.stack, L, b));
        double optimum = 0, exactPsnr = 0, energy = 0;
        for (const auto& M : blocks)
            energy += M.squaredNorm();
        for (PcaSolver solver : kSolvers) {
            PcaOptions o;
            o.solver = solver;
            double best = INFINITY, error = 0, gap = 0;
            for (int rep = 0; rep < 3; ++rep) {
                std::vector<PcaResult> results;
                const double t0 = cpuSeconds();
                for (const auto& M : blocks)
                    results.push_back(computePca(M, 9, o));
                best = std::min(best, cpuSeconds() - t0);
                if (rep > 0)
                    continue;
                for (size_t b = 0; b < blocks.size(); ++b) {
                    const double e = reconstructionError(blocks[b], results[b]);
                    error += e;
                    gap = std::max(gap,
                                   std::abs(results[b].discardedEnergy - e) / std::max(e, 1e-300));
                }
            }
            EncodeSettings s; // the published method: the solver as asked (rd may pick Gram)
            s.profile = Profile::Paper;
            s.k = 9;
            s.threads = 1;
            s.pca.solver = solver;
            auto r = encodeDataSet(c.data, s);
            ASSERT_TRUE(r.isOk()) << r.status().message();
            expectFiniteModel(r->model);
            const double psnr = viewPsnr(c.data, r->model);
            if (solver == PcaSolver::Exact) {
                optimum = error;
                exactPsnr = psnr;
            }
            const double excess = optimum > 0 ? (error - optimum) / optimum : 0.0;
            std::printf("[stability] %-26s %-10s %8.2f %11.4g %11.3g %11.3g %8.3f\n",
                        c.name.c_str(), pcaSolverName(solver), 1e3 * best, error, excess, gap,
                        psnr);
            RecordProperty(c.name + " " + pcaSolverName(solver),
                           std::to_string(1e3 * best) + " ms, excess " + std::to_string(excess) +
                               ", " + std::to_string(psnr) + " dB");
            if (solver == EncodeSettings{}.pca.solver) {
                EXPECT_GT(psnr, exactPsnr - 0.05) << c.name;
                EXPECT_LE(error, optimum * (1 + 1e-3) + kEnergyFloor * energy) << c.name;
            }
        }
    }
}
