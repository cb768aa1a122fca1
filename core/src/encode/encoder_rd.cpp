#include "encode/encoder_rd.h"

#include "bundle/bundle_meta.h"
#include "codec/light_transform.h"
#include "codec/masked_layout.h"
#include "pca/rank_allocation.h"
#include "relume/bundle_format.h"
#include "relume/color.h"
#include "relume/parallel.h"
#include "util/fresh_memory.h"

#include <Eigen/Eigenvalues>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <mutex>

namespace relume::detail {

namespace {

// How much a unit error in Y, Cr or Cb adds to the mean squared error over R, G and B.
struct ChannelWeights {
    double w[3];
    ChannelWeights() {
        for (int c = 0; c < 3; ++c) {
            float ycc[3] = {0, 0, 0}, rgb[3];
            ycc[c] = 1;
            yccToRgb(ycc[0], ycc[1], ycc[2], rgb[0], rgb[1], rgb[2]);
            w[c] =
                (double(rgb[0]) * rgb[0] + double(rgb[1]) * rgb[1] + double(rgb[2]) * rgb[2]) / 3;
        }
    }
};
const ChannelWeights kWeights;

// The ranks' slope: a uniform quantiser at high rate removes ln 2 / 6 * step^2 per bit per value
// (D = step^2 / 12, dD/dR = -2 ln 2 D); scaled by one step^2 for the (normalised) steps here.
constexpr double kRankLambda = 0.1155;

Status cancelled() {
    return Status::error(ErrorCode::Cancelled, "encoding cancelled");
}

// Calls fn(pixelIndex) for every pixel of block b's tile in a padded plane.
template <class Fn> void forTile(const BlockLayout& L, int b, Fn fn) {
    const int bx = b % L.blocksX, by = b / L.blocksX;
    for (int y = 0; y < L.block; ++y)
        for (int x = 0; x < L.block; ++x)
            fn(size_t(by * L.block + y) * L.paddedWidth + size_t(bx * L.block + x));
}

int tileOfDctBlock(const BlockLayout& L, int d) {
    const int dctW = L.paddedWidth / 8, per = L.block / 8;
    return (d / dctW / per) * L.blocksX + (d % dctW) / per;
}

// The steps of eigenimage plane (c, channel): D / (s^ sqrt(w)) where block b keeps c.
std::vector<float> eigenSteps(const BlockLayout& L, const std::vector<double>& sigma, int c,
                              int channel, const std::vector<uint8_t>& ranks, double base) {
    const int blocks = L.count(), dctW = L.paddedWidth / 8, per = L.block / 8;
    std::vector<float> steps(size_t(dctW) * (L.paddedHeight / 8), 0.0f);
    const double w = std::sqrt(kWeights.w[channel]);
    // Tile by tile: one step for its per x per DCT blocks (the decoder makes these per plane).
    for (int b = 0; b < blocks; ++b) {
        const double s = sigma[size_t(c) * blocks + b];
        if (!(c < ranks[size_t(b)] && s > 0))
            continue;
        const float step = float(base / (s * w));
        const int bx = b % L.blocksX, by = b / L.blocksX;
        for (int dy = 0; dy < per; ++dy)
            std::fill_n(steps.begin() + ptrdiff_t(size_t(by * per + dy) * dctW + size_t(bx * per)),
                        per, step);
    }
    return steps;
}

// The mean's steps: D / sqrt(N w); 0 (not coded) in sample blocks, which hold no mean.
std::vector<float> meanSteps(const BlockLayout& L, int samples, int channel, double base,
                             const std::vector<uint8_t>& modes) {
    const int dct = (L.paddedWidth / 8) * (L.paddedHeight / 8);
    std::vector<float> steps(size_t(dct),
                             float(base / std::sqrt(double(samples) * kWeights.w[channel])));
    if (!modes.empty())
        for (int d = 0; d < dct; ++d)
            if (modes[size_t(tileOfDctBlock(L, d))] == kBlockSamples)
                steps[size_t(d)] = 0.0f;
    return steps;
}

// The steps of a sample plane: D / sqrt(w) everywhere (an error shows in one image only).
std::vector<float> sampleSteps(const BlockLayout& L, int channel, double base) {
    const size_t dct = size_t(L.paddedWidth / 8) * (L.paddedHeight / 8);
    return std::vector<float>(dct, float(base / std::sqrt(kWeights.w[channel])));
}

// Plane coder 3's options: the sample blocks' DCs predict each other across tile borders.
PlaneSetCoding planeCoder3(const BlockLayout& L, const std::vector<uint8_t>& modes) {
    PlaneSetCoding coding;
    coding.coder = 3;
    if (modes.empty())
        return coding;
    const int dct = (L.paddedWidth / 8) * (L.paddedHeight / 8);
    coding.dcShared.resize(size_t(dct));
    for (int d = 0; d < dct; ++d)
        coding.dcShared[size_t(d)] = modes[size_t(tileOfDctBlock(L, d))] == kBlockSamples;
    return coding;
}

int contextClass(int c) {
    return std::min(c, 3);
}

// sigma[c * blocks + b]: the root energy of component c's decoded coefficients in block b.
std::vector<double> coefficientNorms(const Model& h, const std::vector<float>& coeff) {
    const int nc = h.components(), blocks = h.layout.count();
    std::vector<double> sigma(size_t(nc) * blocks, 0.0);
    for (int i = 0; i < h.count; ++i)
        for (int c = 0; c < nc; ++c) {
            const float* row = coeff.data() + (size_t(i) * nc + c) * blocks;
            double* s = sigma.data() + size_t(c) * blocks;
            for (int b = 0; b < blocks; ++b)
                s[b] += double(row[b]) * row[b];
        }
    for (double& s : sigma)
        s = std::sqrt(s);
    return sigma;
}

struct CoeffPass {
    std::vector<std::vector<uint8_t>> payloads;
    std::vector<float> recon;              // Model::coeff layout
    std::vector<std::vector<double>> bits; // [c][b]
};

// Codes every component over the blocks whose rank keeps it.
Result<CoeffPass> codeCoefficients(const Model& h, const std::vector<float>& A,
                                   const std::vector<uint8_t>& ranks, const LightPath& path,
                                   double step, const RdQuantiser& q, int threads) {
    const int nc = h.components(), blocks = h.layout.count(), m = h.count;
    CoeffPass out;
    out.payloads.resize(size_t(nc));
    out.bits.assign(size_t(nc), std::vector<double>(size_t(blocks), 0.0));
    out.recon.assign(A.size(), 0.0f);
    std::vector<Status> status(static_cast<size_t>(nc));
    parallelFor(nc, threads, [&](int c, int) {
        const std::vector<int> tiles = activeTiles(h, ranks, c);
        if (tiles.empty())
            return;
        const size_t t = tiles.size();
        std::vector<float> table(size_t(m) * t), recon;
        for (int i = 0; i < m; ++i)
            for (size_t j = 0; j < t; ++j)
                table[size_t(i) * t + j] = A[(size_t(i) * nc + c) * blocks + size_t(tiles[j])];
        ByteWriter w;
        std::vector<double> bits;
        status[size_t(c)] = encodeRdCoefficients(table.data(), m, int(t), path, step,
                                                 contextClass(c), q, w, &recon, &bits);
        if (!status[size_t(c)])
            return;
        for (int i = 0; i < m; ++i)
            for (size_t j = 0; j < t; ++j)
                out.recon[(size_t(i) * nc + c) * blocks + size_t(tiles[j])] =
                    recon[size_t(i) * t + j];
        for (size_t j = 0; j < t; ++j)
            out.bits[size_t(c)][size_t(tiles[j])] = bits[j];
        out.payloads[size_t(c)] = w.take();
    });
    for (const Status& s : status)
        RELUME_TRY(s);
    return out;
}

struct PlanePass {
    std::vector<std::vector<uint8_t>> payloads;
    std::vector<std::vector<float>> recon; // per plane (when kept)
    std::vector<std::vector<double>> bits; // per plane, per 8x8 block
    std::vector<std::vector<double>> se;   // per plane, per 8x8 block (when measured)
};

// Codes `count` planes: planeOf(i, scratch) gives plane i (in scratch or elsewhere), stepsOf(i)
// its steps. measure: the squared error of every 8x8 block, against the plane given. stream:
// the payloads written (else only the estimates: no range coding).
template <class PlaneOf, class StepsOf>
Result<PlanePass> codePlanes(const BlockLayout& L, PlaneOf planeOf, int count, int dcGroup,
                             StepsOf stepsOf, const RdQuantiser& q, bool keepRecon, bool measure,
                             bool stream, int threads, const std::function<bool()>& cancelledFn) {
    const int w = L.paddedWidth, bw = w / 8;
    PlanePass out;
    out.payloads.resize(size_t(count));
    out.recon.resize(size_t(count));
    out.bits.resize(size_t(count));
    out.se.resize(size_t(count));
    std::vector<Status> status(static_cast<size_t>(count));
    // Per worker: the plane's scratch and (when not kept) its reconstruction, reused from plane
    // to plane (fresh 1 MB buffers per plane cost their pages' faults every time).
    struct Buffers {
        std::vector<float> scratch, rec;
    };
    std::vector<Buffers> buffers(size_t(std::max(1, resolveThreads(threads))));
    parallelFor(count, threads, [&](int i, int slot) {
        if (cancelledFn())
            return;
        const std::vector<float> steps = stepsOf(i);
        if (!anyCoded(steps)) { // no block keeps this plane: an empty part
            out.bits[size_t(i)].assign(steps.size(), 0.0);
            if (measure)
                out.se[size_t(i)].assign(steps.size(), 0.0);
            return;
        }
        Buffers& own = buffers[size_t(slot)];
        std::vector<float> kept;
        std::vector<float>& scratch = own.scratch;
        std::vector<float>& rec = keepRecon ? kept : own.rec;
        const float* plane = planeOf(i, scratch);
        ByteWriter wr;
        std::vector<float>* recOut = keepRecon || measure ? &rec : nullptr;
        status[size_t(i)] = stream ? encodeRdPlane(plane, w, L.paddedHeight, steps, dcGroup, q, wr,
                                                   recOut, &out.bits[size_t(i)])
                                   : estimateRdPlane(plane, w, L.paddedHeight, steps, dcGroup, q,
                                                     recOut, &out.bits[size_t(i)]);
        if (measure && status[size_t(i)]) {
            std::vector<double>& se = out.se[size_t(i)];
            se.assign(steps.size(), 0.0);
            for (int y = 0; y < L.paddedHeight; ++y)
                for (int x = 0; x < w; ++x) {
                    const size_t at = size_t(y) * w + x;
                    const double d = double(rec[at]) - plane[at];
                    se[size_t(y / 8) * bw + size_t(x / 8)] += d * d;
                }
        }
        if (keepRecon)
            out.recon[size_t(i)] = std::move(rec);
        out.payloads[size_t(i)] = wr.take();
    });
    if (cancelledFn())
        return cancelled();
    for (const Status& s : status)
        RELUME_TRY(s);
    return out;
}

// Planes held in one array, plane i at planes + i * planeSize.
auto planesIn(const float* planes, size_t planeSize) {
    return [=](int i, std::vector<float>&) { return planes + size_t(i) * planeSize; };
}

// Plane coder 2: the planes i = c * 3 + ch (c < count) in one stream per channel ch; payloads
// [ch], bits per plane i.
template <class PlaneOf, class StepsOf>
Result<PlanePass> codePlaneSets(const BlockLayout& L, PlaneOf planeOf, int count, int dcGroup,
                                StepsOf stepsOf, const RdQuantiser& q, int threads,
                                const std::function<bool()>& cancelledFn,
                                const PlaneSetCoding& coding) {
    PlanePass out;
    out.payloads.resize(3);
    out.bits.resize(size_t(count) * 3);
    std::vector<Status> status(3);
    parallelFor(3, threads, [&](int ch, int) {
        if (cancelledFn())
            return;
        std::vector<std::vector<float>> scratch(static_cast<size_t>(count)),
            steps(static_cast<size_t>(count));
        std::vector<const float*> planes(size_t(count), nullptr);
        for (int c = 0; c < count; ++c) {
            steps[size_t(c)] = stepsOf(c * 3 + ch);
            if (anyCoded(steps[size_t(c)]))
                planes[size_t(c)] = planeOf(c * 3 + ch, scratch[size_t(c)]);
        }
        ByteWriter wr;
        std::vector<std::vector<double>> bits;
        status[size_t(ch)] = encodeRdPlaneSet(planes, L.paddedWidth, L.paddedHeight, steps, dcGroup,
                                              q, wr, nullptr, &bits, coding);
        if (!status[size_t(ch)])
            return;
        for (int c = 0; c < count; ++c)
            out.bits[size_t(c) * 3 + ch] = std::move(bits[size_t(c)]);
        out.payloads[size_t(ch)] = wr.take();
    });
    if (cancelledFn())
        return cancelled();
    for (const Status& st : status)
        RELUME_TRY(st);
    return out;
}

} // namespace

double rdBaseStep(double quality) {
    return std::sqrt(12.0) * std::pow(10.0, -quality / 20.0);
}

double rdLambda(double quality) {
    const double base = rdBaseStep(quality);
    return kRankLambda * base * base;
}

Result<RdStreams> encodeRdStreams(const Model& h, const Decomposition& dec, const EncodeSettings& s,
                                  const std::vector<Eigen::Vector3d>& pathDirections,
                                  const SamplePlanes* samples,
                                  const std::function<bool(double)>& progress) {
    const BlockLayout& L = h.layout;
    const int nc = h.components(), blocks = L.count(), m = h.count, k = h.k;
    const size_t ps = h.planeSize();
    const double base = rdBaseStep(s.quality);
    RdQuantiser q;
    q.rdoq = true; // the planes' indices by the ranks' slope
    q.rdoLambda = kRankLambda;
    // The passes that only estimate (ranks, block modes) quantise with the dead zone: the same
    // decisions (coin, shell, door at quality 38: within 0.2% of the bytes) in less time.
    RdQuantiser qEstimate = q;
    qEstimate.rdoq = false;
    if (pathDirections.size() != size_t(m))
        return Status::error(ErrorCode::Internal, "rd encoder: one direction per sample needed");
    LightPath path = makeLightPath(pathDirections);
    std::atomic<bool> stop{false};
    auto report = [&](double f) {
        if (progress && !progress(f))
            stop = true;
        return !stop;
    };
    auto isCancelled = [&] { return bool(stop); };

    // A = U S and B = V^T from the sqrt(S) split.
    std::vector<float> A(dec.coeff.size()), V;
    assignZeroed(V, dec.eigenYcc.size());
    std::vector<uint8_t> full(size_t(blocks), 0);
    for (int c = 0; c < nc; ++c)
        for (int b = 0; b < blocks; ++b)
            if (dec.singular[size_t(b) * k + c] > 0)
                full[size_t(b)] = uint8_t(c + 1);
    // Per component (each writes its own entries of A and planes of V).
    parallelFor(nc, s.threads, [&](int c, int) {
        for (int b = 0; b < blocks; ++b) {
            const double sig = dec.singular[size_t(b) * k + c];
            const double r = std::sqrt(std::max(sig, 0.0));
            for (int i = 0; i < m; ++i) {
                const size_t at = (size_t(i) * nc + c) * blocks + b;
                A[at] = float(dec.coeff[at] * r);
            }
            if (sig > 0)
                for (int ch = 0; ch < 3; ++ch) {
                    const float* src = dec.eigenYcc.data() + (size_t(c) * 3 + ch) * ps;
                    float* dst = V.data() + (size_t(c) * 3 + ch) * ps;
                    forTile(L, b, [&](size_t at) { dst[at] = float(src[at] / r); });
                }
        }
    });
    if (!report(0.05))
        return cancelled();

    RdStreams out;
    // Pass 1, every component: what each costs and what its quantisation leaves.
    auto c1 = codeCoefficients(h, A, full, path, base, q, s.threads);
    if (!c1)
        return c1.status();
    // The light transform (method 3): the columns coded in their principal modes over the
    // lights, where that costs fewer bits, basis included (the error is the same: the basis is
    // orthonormal and the step the same).
    const bool offerTransform = s.lightTransform && m >= 2 && m <= kMaxTransformSamples;
    const LightPath predictedPath = path;
    // The coefficients over the blocks and components `rk` keeps, coded in their principal
    // modes; the LBAS payload in `payload`.
    auto transformed = [&](const std::vector<uint8_t>& rk, std::vector<uint8_t>& payload,
                           LightPath& tpath) -> Result<CoeffPass> {
        std::vector<Eigen::MatrixXd> grams(static_cast<size_t>(nc));
        std::vector<int> columnsOf(size_t(nc), 0);
        parallelFor(nc, s.threads, [&](int c, int) {
            Eigen::MatrixXd& G = grams[size_t(c)];
            G = Eigen::MatrixXd::Zero(m, m);
            // The columns of the blocks keeping c, then one blocked rank update (a rank-1
            // update per block streamed the m x m matrix once per block: m = 300, 1024 blocks,
            // 32 components took 1.5 G multiply-adds at memory speed).
            const std::vector<int> tiles = activeTiles(h, rk, c);
            const Eigen::Index t = Eigen::Index(tiles.size());
            Eigen::MatrixXd Xt(t, m); // transposed: filled along A's rows
            for (int i = 0; i < m; ++i) {
                const float* row = A.data() + (size_t(i) * nc + c) * blocks;
                for (Eigen::Index j = 0; j < t; ++j)
                    Xt(j, i) = row[tiles[size_t(j)]];
            }
            if (t > 0)
                G.selfadjointView<Eigen::Lower>().rankUpdate(Xt.transpose());
            columnsOf[size_t(c)] = int(tiles.size());
        });
        Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(m, m);
        int columns = 0;
        for (int c = 0; c < nc; ++c) {
            gram += grams[size_t(c)];
            columns += columnsOf[size_t(c)];
        }
        gram = gram.selfadjointView<Eigen::Lower>();
        Eigen::MatrixXd basis;
        payload = writeLightBasis(principalLightModes(gram, columns), base, basis);
        tpath = predictedPath;
        tpath.transform = std::make_shared<const Eigen::MatrixXd>(std::move(basis));
        return codeCoefficients(h, A, rk, tpath, base, q, s.threads);
    };
    auto totalBits = [&](const CoeffPass& pass) {
        double t = 0;
        for (const auto& perBlock : pass.bits)
            for (double b : perBlock)
                t += b;
        return t;
    };
    // The light transform (method 3) where it costs fewer bits, basis included (the error is
    // the same: the basis is orthonormal and the step the same). Chosen here for the ranks and
    // modes, and again in pass 2 over the blocks that then code coefficients.
    if (offerTransform) {
        std::vector<uint8_t> payload;
        LightPath tpath;
        auto t1 = transformed(full, payload, tpath);
        if (!t1)
            return t1.status();
        if (totalBits(*t1) + 8.0 * double(payload.size()) < totalBits(*c1)) {
            path = std::move(tpath);
            c1 = std::move(t1);
        }
    }
    const std::vector<double> sigma = coefficientNorms(h, c1->recon);
    if (!report(0.15))
        return cancelled();
    auto e1 = codePlanes(
        L, planesIn(V.data(), ps), nc * 3, L.block / 8,
        [&](int i) { return eigenSteps(L, sigma, i / 3, i % 3, full, base); }, qEstimate, false,
        true, false, s.threads, isCancelled);
    if (!e1)
        return e1.status();
    out.passes = 1;
    if (!report(0.55))
        return cancelled();

    RankProblem p;
    p.units = blocks;
    p.k = k;
    p.gain.assign(size_t(blocks) * k, 0.0);
    p.bits.assign(size_t(blocks) * k, 0.0);
    double coeffErr = 0;
    std::vector<double> eigenErrOf(size_t(nc), 0.0);
    parallelFor(nc, s.threads, [&](int c, int) {
        const int per = L.block / 8, dctW = L.paddedWidth / 8;
        for (int b = 0; b < blocks; ++b) {
            if (c >= full[size_t(b)])
                continue;
            const double sig = dec.singular[size_t(b) * k + c];
            double dA = 0;
            for (int i = 0; i < m; ++i) {
                const size_t at = (size_t(i) * nc + c) * blocks + b;
                const double d = double(c1->recon[at]) - A[at];
                dA += d * d;
            }
            double dB = 0, bits = c1->bits[size_t(c)][size_t(b)];
            const double s2 = sigma[size_t(c) * blocks + b] * sigma[size_t(c) * blocks + b];
            for (int ch = 0; ch < 3; ++ch) {
                const size_t plane = size_t(c) * 3 + ch;
                // The plane's squared error over the tile (its 8x8 blocks' sums, measured while
                // coding: the reconstructions are not kept).
                const std::vector<double>& se = e1->se[plane];
                const std::vector<double>& pb = e1->bits[plane];
                const int bx = b % L.blocksX, by = b / L.blocksX;
                double tileSe = 0;
                for (int dy = 0; dy < per; ++dy)
                    for (int dx = 0; dx < per; ++dx) {
                        const size_t d = size_t(by * per + dy) * dctW + size_t(bx * per + dx);
                        bits += pb[d];
                        tileSe += se.empty() ? 0.0 : se[d];
                    }
                dB += kWeights.w[ch] * tileSe;
            }
            p.gain[size_t(b) * k + c] = sig * sig - dA - s2 * dB;
            eigenErrOf[size_t(c)] += s2 * dB;
            p.bits[size_t(b) * k + c] = bits;
        }
    });
    double eigenErr = 0;
    for (double e : eigenErrOf)
        eigenErr += e;
    const double lambda = rdLambda(s.quality);
    std::vector<uint8_t> ranks = s.rank == RankMode::Fixed ? full : chooseRanks(p, lambda);
    for (int b = 0; b < blocks; ++b)
        ranks[size_t(b)] = std::min(ranks[size_t(b)], full[size_t(b)]);
    e1->se.clear();
    if (!report(0.6))
        return cancelled();

    // Block modes: where coding the samples themselves costs less than the block's PCA at the
    // same slope (sharp detail that differs from light to light, such as a JPEG capture's own
    // 8x8 DCT noise), the block keeps its samples: coefficients the identity, no mean.
    std::vector<uint8_t> modes;
    // Only where the samples are at most twice the PCA's cap: k still bounds what a block costs
    // to relight (within a factor 2; 3 samples between lights with the piecewise weights).
    if (samples && s.sampleBlocks && s.rank == RankMode::Adaptive && m <= bundle::kMaxK &&
        m <= 2 * s.k) {
        const int dctW = L.paddedWidth / 8, per = L.block / 8;
        auto tileSum = [&](const std::vector<double>& v, int b) {
            const int bx = b % L.blocksX, by = b / L.blocksX;
            double t = 0;
            for (int dy = 0; dy < per; ++dy)
                for (int dx = 0; dx < per; ++dx)
                    t += v[size_t(by * per + dy) * dctW + size_t(bx * per + dx)];
            return t;
        };
        const std::vector<uint8_t> none;
        auto mean0 = codePlanes(
            L, planesIn(dec.meanYcc.data(), ps), 3, 0,
            [&](int i) { return meanSteps(L, m, i, base, none); }, qEstimate, false, true, false,
            s.threads, isCancelled);
        if (!mean0)
            return mean0.status();
        auto raw = codePlanes(
            L,
            [&](int i, std::vector<float>& scratch) {
                scratch.resize(ps);
                samples->plane(i / 3, i % 3, scratch.data());
                return static_cast<const float*>(scratch.data());
            },
            m * 3, L.block / 8, [&](int i) { return sampleSteps(L, i % 3, base); }, qEstimate,
            false, true, false, s.threads, isCancelled);
        if (!raw)
            return raw.status();
        std::vector<uint8_t> mode(size_t(blocks), kBlockPca);
        bool any = false;
        for (int b = 0; b < blocks; ++b) {
            // The block's PCA: what its ranks leave out and its quantisers add, plus the mean's
            // error in every image; its bits.
            double seP = dec.tiles[size_t(b)].discarded, bitsP = 0;
            for (int c = 0; c < full[size_t(b)]; ++c) {
                const double sig = dec.singular[size_t(b) * k + c];
                if (c < ranks[size_t(b)]) {
                    seP += sig * sig - p.gain[size_t(b) * k + c];
                    bitsP += p.bits[size_t(b) * k + c];
                } else {
                    seP += sig * sig;
                }
            }
            double seS = 0, bitsS = 0;
            for (int ch = 0; ch < 3; ++ch) {
                seP += double(m) * kWeights.w[ch] * tileSum(mean0->se[size_t(ch)], b);
                bitsP += tileSum(mean0->bits[size_t(ch)], b);
                for (int i = 0; i < m; ++i) {
                    seS += kWeights.w[ch] * tileSum(raw->se[size_t(i) * 3 + ch], b);
                    bitsS += tileSum(raw->bits[size_t(i) * 3 + ch], b);
                }
            }
            if (seS + lambda * bitsS < seP + lambda * bitsP) {
                mode[size_t(b)] = kBlockSamples;
                any = true;
            }
        }
        if (any)
            modes = std::move(mode);
        if (!report(0.7))
            return cancelled();
    }
    const bool anySamples = !modes.empty();
    // Ranks as written (a sample block keeps m components) and as the coefficient streams see
    // them (a sample block codes none: they are the identity).
    std::vector<uint8_t> codedRanks = ranks;
    out.k = anySamples ? std::max(nc, m) : nc;
    out.ranks = ranks;
    if (anySamples)
        for (int b = 0; b < blocks; ++b)
            if (modes[size_t(b)] == kBlockSamples) {
                codedRanks[size_t(b)] = 0;
                out.ranks[size_t(b)] = uint8_t(m);
            }
    const int ncOut = out.k;
    // The eigenvector steps' scale per component and block: the coefficients' energy, 1 for the
    // identity of a sample block (as the decoder computes them).
    std::vector<double> sigmaOut(size_t(ncOut) * blocks, 0.0);
    for (int c = 0; c < ncOut; ++c)
        for (int b = 0; b < blocks; ++b)
            sigmaOut[size_t(c) * blocks + b] = anySamples && modes[size_t(b)] == kBlockSamples
                                                   ? (c < m ? 1.0 : 0.0)
                                               : c < nc ? sigma[size_t(c) * blocks + b]
                                                        : 0.0;

    // Pass 2: the streams written, over the ranks chosen.
    auto c2 = codeCoefficients(h, A, codedRanks, predictedPath, base, q, s.threads);
    if (!c2)
        return c2.status();
    {
        // The coefficients' coder 2 (methods 10-11) where it costs less than coder 1 at the
        // slope: bits + error / lambda. (The ranks and modes above were chosen with coder 1's
        // costs: with coder 2's, pass 1 let more of the coin's blocks keep their PCA, and the
        // bundle came out 0.1-0.5% larger at the same PSNR.)
        auto fitted = codeCoefficients(h, A, codedRanks, makeLightPath(pathDirections, 2), base, q,
                                       s.threads);
        if (!fitted)
            return fitted.status();
        auto cost = [&](const CoeffPass& pass) {
            double se = 0;
            for (size_t at = 0; at < A.size(); ++at) {
                const double d = double(pass.recon[at]) - A[at];
                se += d * d;
            }
            return totalBits(pass) + se / (base * base * q.rdoLambda);
        };
        if (cost(*fitted) < cost(*c2)) {
            c2 = std::move(fitted);
            out.coefficientCoder = 2;
        }
    }
    if (offerTransform) {
        std::vector<uint8_t> payload;
        LightPath tpath;
        auto t2 = transformed(codedRanks, payload, tpath);
        if (!t2)
            return t2.status();
        if (totalBits(*t2) + 8.0 * double(payload.size()) < totalBits(*c2)) {
            c2 = std::move(t2);
            out.lightBasis = std::move(payload);
            out.coefficientCoder = 1; // transform-coded columns: method 9
        }
    }
    // The eigenimage steps from the coefficients as the decoder will have them.
    const std::vector<double> sigma2 = coefficientNorms(h, c2->recon);
    for (int c = 0; c < nc; ++c)
        for (int b = 0; b < blocks; ++b)
            if (!anySamples || modes[size_t(b)] != kBlockSamples)
                sigmaOut[size_t(c) * blocks + b] = sigma2[size_t(c) * blocks + b];
    c2->payloads.resize(size_t(ncOut));
    auto eigenPlane = [&](int i, std::vector<float>& scratch) -> const float* {
        const int c = i / 3, ch = i % 3;
        if (!anySamples)
            return V.data() + size_t(i) * ps;
        // V's own plane where it has one (V is not read after this pass: its sample blocks are
        // overwritten in place, no copy of the plane), else a zero plane.
        float* plane = V.data() + size_t(i) * ps;
        if (c >= nc) {
            scratch.assign(ps, 0.0f);
            plane = scratch.data();
        }
        if (c < m) {
            thread_local std::vector<float> sample; // reused: a fresh one faults its pages
            sample.resize(ps);
            samples->plane(c, ch, sample.data());
            for (int b = 0; b < blocks; ++b)
                if (modes[size_t(b)] == kBlockSamples)
                    forTile(L, b, [&](size_t at) { plane[at] = sample[at]; });
        }
        return static_cast<const float*>(plane);
    };
    auto e2 = codePlaneSets(
        L, eigenPlane, ncOut, L.block / 8,
        [&](int i) { return eigenSteps(L, sigmaOut, i / 3, i % 3, out.ranks, base); }, q, s.threads,
        isCancelled, planeCoder3(L, modes));
    if (!e2)
        return e2.status();
    if (!report(0.9))
        return cancelled();
    auto mp = codePlanes(
        L, planesIn(dec.meanYcc.data(), ps), 3, 0,
        [&](int i) { return meanSteps(L, m, i, base, modes); }, q, true, false, true, s.threads,
        isCancelled);
    if (!mp)
        return mp.status();
    out.modes = modes;
    out.passes = 2;

    double meanErr = 0;
    for (int ch = 0; ch < 3; ++ch)
        for (int b = 0; b < blocks; ++b)
            if (!anySamples || modes[size_t(b)] != kBlockSamples)
                forTile(L, b, [&](size_t i) {
                    const double d =
                        double(mp->recon[size_t(ch)][i]) - dec.meanYcc[size_t(ch) * ps + i];
                    meanErr += d * d;
                });
    for (int c = 0; c < nc; ++c)
        for (int b = 0; b < blocks; ++b) {
            if (c >= codedRanks[size_t(b)])
                continue;
            for (int i = 0; i < m; ++i) {
                const size_t at = (size_t(i) * nc + c) * blocks + b;
                const double d = double(c2->recon[at]) - A[at];
                coeffErr += d * d;
            }
        }
    out.meanPlaneMse = meanErr / (3.0 * double(ps));
    out.coeffMse = A.empty() ? 0 : coeffErr / double(A.size());
    // The eigenimages' error as it lands in the images (pass 1, all components), per value.
    out.eigenPlaneMse = eigenErr / (double(m) * 3.0 * double(ps));
    // Bytes per tile: the 8x8 blocks' bits of every plane plus the coefficient bits.
    out.tileBytes.assign(size_t(blocks), 0.0);
    for (const PlanePass* pass : {&*e2, &*mp})
        for (const auto& bits : pass->bits)
            for (size_t d = 0; d < bits.size(); ++d)
                out.tileBytes[size_t(tileOfDctBlock(L, int(d)))] += bits[d] / 8.0;
    for (int c = 0; c < nc; ++c)
        for (int b = 0; b < blocks; ++b)
            out.tileBytes[size_t(b)] += c2->bits[size_t(c)][size_t(b)] / 8.0;
    out.mean = writeParts(mp->payloads);
    out.eigen = writeParts(e2->payloads);
    out.coeff = writeParts(c2->payloads);
    report(1.0);
    return out;
}

namespace {

// Channel ch of component c's decoded plane into the packed tiles of the blocks that keep c.
void packPlane(Model& m, int c, int ch, const float* plane) {
    const BlockLayout& L = m.layout;
    const int B = L.block, pw = L.paddedWidth;
    for (int b = 0; b < L.count(); ++b) {
        const int64_t at = m.packedAt[size_t(c) * L.count() + b];
        if (at < 0)
            continue;
        float* t = m.packedYcc.data() + at + size_t(ch) * B * B;
        const float* src = plane + size_t((b / L.blocksX) * B) * pw + size_t((b % L.blocksX) * B);
        for (int y = 0; y < B; ++y)
            std::copy_n(src + size_t(y) * pw, B, t + size_t(y) * B);
    }
}

} // namespace

Status decodeRdStreams(Model& m, double quality, std::span<const uint8_t> mean,
                       std::span<const uint8_t> eigen, std::span<const uint8_t> coeff,
                       std::span<const uint8_t> modeChunk, std::span<const uint8_t> lightBasis,
                       int eigenCoder, int threads, int coefficientCoder) {
    const BlockLayout& L = m.layout;
    const int nc = m.components(), blocks = L.count();
    const size_t ps = m.planeSize();
    const bool packed = m.packed();
    if (!std::isfinite(quality) || quality < -100 || quality > 400)
        return Status::error(ErrorCode::FormatError, "META chunk: quality out of range");
    const double base = rdBaseStep(quality);
    std::vector<std::span<const uint8_t>> meanParts, eigenParts, coeffParts;
    RELUME_TRY(readParts(mean, 3, meanParts, "MEAN"));
    const bool planeSets = eigenCoder >= 2;
    RELUME_TRY(readParts(eigen, planeSets ? 3 : size_t(nc) * 3, eigenParts, "EIGN"));
    RELUME_TRY(readParts(coeff, size_t(nc), coeffParts, "COEF"));
    const std::vector<uint8_t> ranks =
        m.rank.empty() ? std::vector<uint8_t>(size_t(blocks), uint8_t(m.k)) : m.rank;
    // Sample blocks: rank m, no coefficients coded (the identity), no mean.
    std::vector<uint8_t> modes, codedRanks = ranks;
    if (!modeChunk.empty()) {
        if (modeChunk.size() != size_t(blocks))
            return Status::error(ErrorCode::FormatError,
                                 "MODE chunk: " + std::to_string(modeChunk.size()) +
                                     " entries for " + std::to_string(blocks) + " blocks");
        modes.assign(modeChunk.begin(), modeChunk.end());
        for (int b = 0; b < blocks; ++b) {
            if (modes[size_t(b)] > kBlockSamples)
                return Status::error(ErrorCode::FormatError, "MODE chunk: unknown block mode " +
                                                                 std::to_string(modes[size_t(b)]));
            if (modes[size_t(b)] == kBlockSamples) {
                if (ranks[size_t(b)] != m.count || m.count > nc)
                    return Status::error(
                        ErrorCode::FormatError,
                        "MODE chunk: a sample block needs rank m = " + std::to_string(m.count) +
                            " (k = " + std::to_string(nc) + ")");
                codedRanks[size_t(b)] = 0;
            }
        }
    }
    if (coefficientCoder != 1 && coefficientCoder != 2)
        return Status::error(ErrorCode::Internal, "rd decoder: unknown coefficient coder");
    LightPath path = makeLightPath(m.directions, coefficientCoder);
    if (!lightBasis.empty()) {
        Eigen::MatrixXd basis;
        RELUME_TRY(readLightBasis(lightBasis, m.count, basis));
        path.transform = std::make_shared<const Eigen::MatrixXd>(std::move(basis));
    }

    std::mutex errorMutex;
    Status first;
    auto fail = [&](const Status& s) {
        std::lock_guard lock(errorMutex);
        if (first)
            first = s;
    };
    parallelFor(nc, threads, [&](int c, int) {
        const std::vector<int> tiles = activeTiles(m, codedRanks, c);
        const std::string name = "COEF component " + std::to_string(c) + ": ";
        if (tiles.empty()) {
            if (!coeffParts[size_t(c)].empty())
                fail(Status::error(ErrorCode::FormatError,
                                   name + "data for a component no block keeps"));
            return;
        }
        const size_t t = tiles.size();
        std::vector<float> table(size_t(m.count) * t);
        ByteReader r(coeffParts[size_t(c)]);
        Status s =
            decodeRdCoefficients(r, m.count, int(t), path, base, contextClass(c), table.data());
        if (s && r.remaining() != 0)
            s = Status::error(ErrorCode::FormatError, "trailing bytes or wrong size");
        if (!s) {
            fail(Status::error(s.code(), name + s.message()));
            return;
        }
        for (int i = 0; i < m.count; ++i)
            for (size_t j = 0; j < t; ++j)
                m.coeff[(size_t(i) * nc + c) * blocks + size_t(tiles[j])] =
                    table[size_t(i) * t + j];
    });
    RELUME_TRY(first);
    for (int b = 0; b < blocks; ++b)
        if (!modes.empty() && modes[size_t(b)] == kBlockSamples)
            for (int i = 0; i < m.count; ++i)
                m.coeff[(size_t(i) * nc + i) * blocks + b] = 1.0f;
    const std::vector<double> sigma = coefficientNorms(m, m.coeff);
    auto decodeMeanPlane = [&](int plane) {
        const std::vector<float> steps = meanSteps(L, m.count, plane, base, modes);
        const std::string name = "MEAN plane " + std::to_string(plane) + ": ";
        if (!anyCoded(steps)) {
            if (!meanParts[size_t(plane)].empty())
                fail(Status::error(ErrorCode::FormatError,
                                   name + "data for a component no block keeps"));
            return;
        }
        ByteReader r(meanParts[size_t(plane)]);
        Status s = decodeRdPlane(r, L.paddedWidth, L.paddedHeight, steps, 0,
                                 m.meanYcc.data() + size_t(plane) * ps, size_t(L.paddedWidth));
        if (s && r.remaining() != 0)
            s = Status::error(ErrorCode::FormatError, "trailing bytes after a coded plane");
        if (!s)
            fail(Status::error(s.code(), name + s.message()));
    };
    if (planeSets) {
        PlaneSetCoding coding;
        if (eigenCoder == 3)
            coding = planeCoder3(L, modes);
        parallelFor(6, threads, [&](int i, int) {
            if (i < 3) {
                decodeMeanPlane(i);
                return;
            }
            const int ch = i - 3;
            std::vector<std::vector<float>> steps(static_cast<size_t>(nc));
            std::vector<float*> out(static_cast<size_t>(nc));
            // A packed model: every plane into one scratch plane, packed as it is done.
            std::vector<float> scratch;
            if (packed)
                scratch.resize(ps);
            for (int c = 0; c < nc; ++c) {
                steps[size_t(c)] = eigenSteps(L, sigma, c, ch, ranks, base);
                out[size_t(c)] =
                    packed ? scratch.data() : m.eigenYcc.data() + (size_t(c) * 3 + ch) * ps;
            }
            ByteReader r(eigenParts[size_t(ch)]);
            Status s = decodeRdPlaneSet(r, L.paddedWidth, L.paddedHeight, steps, L.block / 8, out,
                                        size_t(L.paddedWidth), coding,
                                        packed ? std::function<void(size_t)>([&](size_t c) {
                                            packPlane(m, int(c), ch, scratch.data());
                                        })
                                               : std::function<void(size_t)>());
            if (s && r.remaining() != 0)
                s = Status::error(ErrorCode::FormatError, "trailing bytes after a coded plane set");
            if (!s)
                fail(Status::error(s.code(),
                                   "EIGN channel " + std::to_string(ch) + ": " + s.message()));
        });
        return first;
    }
    parallelFor(3 + nc * 3, threads, [&](int i, int) {
        if (i < 3) {
            decodeMeanPlane(i);
            return;
        }
        const int plane = i - 3;
        const std::vector<float> steps = eigenSteps(L, sigma, plane / 3, plane % 3, ranks, base);
        const std::span<const uint8_t> part = eigenParts[size_t(plane)];
        const std::string name = "EIGN plane " + std::to_string(plane) + ": ";
        if (!anyCoded(steps)) {
            if (!part.empty())
                fail(Status::error(ErrorCode::FormatError,
                                   name + "data for a component no block keeps"));
            return;
        }
        ByteReader r(part);
        thread_local std::vector<float> scratch; // a packed model's plane, reused
        if (packed)
            scratch.resize(ps);
        Status s = decodeRdPlane(r, L.paddedWidth, L.paddedHeight, steps, L.block / 8,
                                 packed ? scratch.data() : m.eigenYcc.data() + size_t(plane) * ps,
                                 size_t(L.paddedWidth));
        if (s && packed)
            packPlane(m, plane / 3, plane % 3, scratch.data());
        if (s && r.remaining() != 0)
            s = Status::error(ErrorCode::FormatError, "trailing bytes after a coded plane");
        if (!s)
            fail(Status::error(s.code(), name + s.message()));
    });
    return first;
}

} // namespace relume::detail
