#include "pca/block_decomposition.h"

#include "util/fresh_memory.h"

#include "relume/color.h"
#include "relume/parallel.h"
#include "relume/pca.h"

#include <Eigen/Core>
#include <algorithm>

namespace relume::detail {

namespace {

// The stored samples in the coded domain (linear radiance, as stored, or log), through a table
// for integer formats.
class LinearSource {
public:
    LinearSource(const ImageStack& s, CodedDomain domain) : s_(s), domain_(domain) {
        auto curve = [&](double v) { return toDomain(float(v)); };
        if (s.format == SampleFormat::UInt8) {
            lut_.resize(256);
            for (int i = 0; i < 256; ++i)
                lut_[size_t(i)] = curve(i / 255.0);
        } else if (s.format == SampleFormat::UInt16) {
            lut_.resize(65536);
            for (int i = 0; i < 65536; ++i)
                lut_[size_t(i)] = curve(i / 65535.0);
        }
    }
    // RGB of pixel (x, y) of image i, already clamped.
    void rgb(int i, int x, int y, float out[3]) const {
        const size_t at = ((size_t(i) * s_.height + y) * s_.width + x) * 3;
        switch (s_.format) {
        case SampleFormat::UInt8:
            for (int c = 0; c < 3; ++c)
                out[c] = lut_[s_.u8[at + c]];
            break;
        case SampleFormat::UInt16:
            for (int c = 0; c < 3; ++c)
                out[c] = lut_[s_.u16[at + c]];
            break;
        case SampleFormat::Float:
            for (int c = 0; c < 3; ++c)
                out[c] = toDomain(s_.f32[at + c]);
            break;
        }
    }

    // Channel ch (Y, Cr, Cb) of row y of image i, the image's width of values: rgb() and
    // rgbToYcc per pixel, the format's branch taken once per row.
    void channelRow(int i, int y, int ch, float* out) const {
        const size_t at = (size_t(i) * s_.height + y) * s_.width * 3;
        auto put = [&](int x, float r, float g, float b) {
            float ycc[3];
            rgbToYcc(r, g, b, ycc[0], ycc[1], ycc[2]);
            out[x] = ycc[ch];
        };
        const float* lut = lut_.data();
        switch (s_.format) {
        case SampleFormat::UInt8: {
            const uint8_t* p = s_.u8.data() + at;
            for (int x = 0; x < s_.width; ++x, p += 3)
                put(x, lut[p[0]], lut[p[1]], lut[p[2]]);
            break;
        }
        case SampleFormat::UInt16: {
            const uint16_t* p = s_.u16.data() + at;
            for (int x = 0; x < s_.width; ++x, p += 3)
                put(x, lut[p[0]], lut[p[1]], lut[p[2]]);
            break;
        }
        case SampleFormat::Float: {
            const float* p = s_.f32.data() + at;
            for (int x = 0; x < s_.width; ++x, p += 3)
                put(x, toDomain(p[0]), toDomain(p[1]), toDomain(p[2]));
            break;
        }
        }
    }

private:
    const ImageStack& s_;
    CodedDomain domain_;
    std::vector<float> lut_;
    float toDomain(float v) const {
        if (domain_ == CodedDomain::Stored)
            return v;
        const float linear = s_.transfer == Transfer::SRGB ? srgbToLinear(v) : v;
        return domain_ == CodedDomain::Log ? linearToDomain(domain_, Transfer::Linear, linear)
                                           : linear;
    }
};

} // namespace

struct SamplePlanes::Impl {
    LinearSource src;
    BlockLayout layout;
    Impl(const DataSet& d, const Model& h) : src(d.stack, h.domain), layout(h.layout) {}
};

SamplePlanes::SamplePlanes(const DataSet& data, const Model& header)
    : impl_(std::make_unique<Impl>(data, header)) {}
SamplePlanes::~SamplePlanes() = default;

void SamplePlanes::plane(int i, int ch, float* out) const {
    const BlockLayout& L = impl_->layout;
    const size_t pw = size_t(L.paddedWidth);
    for (int y = 0; y < L.paddedHeight; ++y) {
        float* row = out + size_t(y) * pw;
        if (y < L.height)
            impl_->src.channelRow(i, y, ch, row);
        else // padding: the last row repeated
            std::copy_n(out + size_t(L.height - 1) * pw, pw, row);
        std::fill(row + L.width, row + pw, row[L.width - 1]); // and the last column
    }
}

Decomposition decomposeBlocks(const DataSet& data, const Model& h, const EncodeSettings& settings,
                              const std::function<bool()>& onBlockDone, bool& cancelled) {
    const BlockLayout& L = h.layout;
    const int B = L.block, B2 = B * B, n = 3 * B2;
    const int m = h.count, nc = h.components(), blocks = L.count();
    const int pw = L.paddedWidth;
    const size_t ps = h.planeSize();
    const bool mixed = h.color == ColorMode::Mixed;

    Decomposition d;
    assignZeroed(d.meanYcc, ps * 3);
    assignZeroed(d.eigenYcc, ps * 3 * size_t(nc));
    assignZeroed(d.coeff, size_t(m) * nc * blocks);
    d.tiles.resize(size_t(blocks));
    d.k = settings.k;
    d.singular.assign(size_t(mixed ? 1 : 3) * blocks * settings.k, 0.0f);
    std::vector<double> discarded(size_t(blocks), 0.0);
    const LinearSource src(data.stack, h.domain);
    std::atomic<bool> stop{false};

    std::vector<Eigen::MatrixXd> work(size_t(resolveThreads(settings.threads)));
    parallelFor(blocks, settings.threads, [&](int b, int slot) {
        if (stop)
            return;
        const int bx = b % L.blocksX, by = b / L.blocksX;
        // Per worker, reused from block to block: a fresh 1.8 MB matrix (m = 300) faults its
        // pages every time.
        Eigen::MatrixXd& X = work[size_t(slot)];
        X.resize(m, n);
        for (int i = 0; i < m; ++i) {
            for (int yy = 0; yy < B; ++yy) {
                const int y = std::min(by * B + yy, L.height - 1);
                for (int xx = 0; xx < B; ++xx) {
                    const int x = std::min(bx * B + xx, L.width - 1);
                    float rgb[3] = {0, 0, 0}, ycc[3];
                    src.rgb(i, x, y, rgb);
                    rgbToYcc(rgb[0], rgb[1], rgb[2], ycc[0], ycc[1], ycc[2]);
                    const int p = yy * B + xx;
                    X(i, p) = ycc[0];
                    X(i, B2 + p) = ycc[1];
                    X(i, 2 * B2 + p) = ycc[2];
                }
            }
        }
        const Eigen::RowVectorXd mean = X.colwise().mean();
        X.rowwise() -= mean;
        auto pixelIndex = [&](int p) {
            return size_t(by * B + p / B) * pw + size_t(bx * B + p % B);
        };
        for (int c = 0; c < 3; ++c)
            for (int p = 0; p < B2; ++p)
                d.meanYcc[size_t(c) * ps + pixelIndex(p)] = float(mean(c * B2 + p));

        TileStats& tile = d.tiles[size_t(b)];
        const int groups = mixed ? 1 : 3;
        for (int g = 0; g < groups; ++g) {
            const int col0 = mixed ? 0 : g * B2, cols = mixed ? n : B2;
            PcaResult r = mixed ? computePca(X, settings.k, settings.pca)
                                : computePca(Eigen::MatrixXd(X.middleCols(col0, cols)), settings.k,
                                             settings.pca);
            tile.energy += r.totalEnergy;
            tile.discarded += r.discardedEnergy;
            for (Eigen::Index s = 0; s < r.singular.size(); ++s)
                tile.singular.push_back(float(r.singular(s)));
            for (int j = 0; j < int(r.A.cols()); ++j) {
                const int comp = g * settings.k + j;
                d.singular[(size_t(g) * blocks + b) * settings.k + j] =
                    j < r.singular.size() ? float(r.singular(j)) : 0.0f;
                for (int i = 0; i < m; ++i)
                    d.coeff[(size_t(i) * nc + comp) * blocks + b] = float(r.A(i, j));
                // Column col = (ch - the group's first channel) * B2 + yy * B + xx, into the
                // tile's rows (no divisions per value).
                const int chBegin = col0 / B2, chEnd = chBegin + cols / B2;
                for (int ch = chBegin; ch < chEnd; ++ch)
                    for (int yy = 0; yy < B; ++yy) {
                        float* dst = d.eigenYcc.data() + (size_t(comp) * 3 + ch) * ps +
                                     size_t(by * B + yy) * pw + size_t(bx * B);
                        const int rowCol = (ch - chBegin) * B2 + yy * B;
                        for (int xx = 0; xx < B; ++xx)
                            dst[xx] = float(r.B(j, rowCol + xx));
                    }
            }
        }
        if (!mixed)
            std::sort(tile.singular.begin(), tile.singular.end(), std::greater<float>());
        discarded[size_t(b)] = tile.discarded;
        if (!onBlockDone())
            stop = true;
    });
    cancelled = stop;
    for (double v : discarded)
        d.discardedEnergy += v;
    return d;
}

Model pcaHeader(const EncodeSettings& settings, const ImageStack& st) {
    Model h;
    h.layout = BlockLayout(st.width, st.height, fixedBlock(settings));
    h.count = st.count;
    h.k = settings.k;
    h.color = settings.color;
    h.transfer = st.transfer;
    h.sourceFormat = st.format;
    h.domain = effectiveDomain(settings, st.format);
    return h;
}

} // namespace relume::detail
