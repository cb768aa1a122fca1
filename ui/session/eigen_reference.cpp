#include "session/eigen_reference.h"

#include "relume/block_layout.h"
#include "relume/color.h"
#include "relume/pca.h"

#include <Eigen/Core>
#include <algorithm>

namespace relume::ui {

namespace {
// A sample in the coded domain, as the encoder's block matrices hold it: the stored value
// (Stored), linear radiance (Linear) or the log curve of it (Log).
float codedValue(const relume::ImageStack& st, relume::CodedDomain domain, int i, int x, int y,
                 int c) {
    if (domain == relume::CodedDomain::Stored) {
        x = std::clamp(x, 0, st.width - 1);
        y = std::clamp(y, 0, st.height - 1);
        const size_t k = ((size_t(i) * st.height + y) * st.width + x) * 3 + c;
        switch (st.format) {
        case relume::SampleFormat::UInt8:
            return k < st.u8.size() ? st.u8[k] / 255.0f : 0.0f;
        case relume::SampleFormat::UInt16:
            return k < st.u16.size() ? st.u16[k] / 65535.0f : 0.0f;
        default:
            return k < st.f32.size() ? st.f32[k] : 0.0f;
        }
    }
    const float linear = st.linear(i, x, y, c);
    return domain == relume::CodedDomain::Log
               ? relume::linearToDomain(domain, relume::Transfer::Linear, linear)
               : linear;
}
} // namespace

relume::Result<EigenReference> computeEigenReference(const relume::DataSet& data,
                                                     const relume::EncodeSettings& requested,
                                                     const relume::ProgressFn& progress) {
    const auto& st = data.stack;
    // What the encoder runs with (rd: k capped at the lights - 1, the Gram solver for few).
    const relume::EncodeSettings s = relume::resolveSettings(requested, st.count);
    const relume::CodedDomain domain = relume::effectiveDomain(s, st.format);
    const bool rd = s.profile == relume::Profile::Rd;
    if (st.count <= 0 || st.width <= 0 || st.height <= 0)
        return relume::Status::error(relume::ErrorCode::InvalidArgument,
                                     "eigenimage reference: the data set is empty");
    const relume::BlockLayout layout(st.width, st.height, s.block);
    const bool mixed = s.color == relume::ColorMode::Mixed;
    const int comps = mixed ? s.k : 3 * s.k;
    const int B = s.block, B2 = B * B, m = st.count;
    const int pw = layout.paddedWidth, ph = layout.paddedHeight;
    const size_t plane = size_t(pw) * ph;

    EigenReference ref;
    ref.key = pcaKey(requested);
    ref.components = comps;
    ref.paddedWidth = pw;
    ref.paddedHeight = ph;
    ref.eigenYcc.assign(size_t(comps) * 3 * plane, 0.0f);

    Eigen::MatrixXd ycc(m, 3 * B2); // one block: rows = images, columns = [Y | Cr | Cb] pixels
    for (int b = 0; b < layout.count(); ++b) {
        if (progress && !progress("eigenimage reference", double(b) / layout.count()))
            return relume::Status::error(relume::ErrorCode::Cancelled, "cancelled");
        const int bx = (b % layout.blocksX) * B, by = (b / layout.blocksX) * B;
        for (int i = 0; i < m; ++i)
            for (int y = 0; y < B; ++y)
                for (int x = 0; x < B; ++x) {
                    // Coordinates are clamped: the edge padding the encoder uses.
                    float Y, Cr, Cb;
                    relume::rgbToYcc(codedValue(st, domain, i, bx + x, by + y, 0),
                                     codedValue(st, domain, i, bx + x, by + y, 1),
                                     codedValue(st, domain, i, bx + x, by + y, 2), Y, Cr, Cb);
                    const int p = y * B + x;
                    ycc(i, p) = Y;
                    ycc(i, B2 + p) = Cr;
                    ycc(i, 2 * B2 + p) = Cb;
                }
        ycc.rowwise() -= ycc.colwise().mean();
        auto store = [&](const Eigen::MatrixXd& Bm, int compBase, int channelFirst, int channels) {
            for (int j = 0; j < Bm.rows(); ++j)
                for (int c = 0; c < channels; ++c) {
                    float* dst =
                        ref.eigenYcc.data() + (size_t(compBase + j) * 3 + channelFirst + c) * plane;
                    for (int y = 0; y < B; ++y)
                        for (int x = 0; x < B; ++x)
                            dst[size_t(by + y) * pw + bx + x] = float(Bm(j, c * B2 + y * B + x));
                }
        };
        if (mixed) {
            const auto pca = relume::computePca(ycc, s.k, s.pca);
            if (rd) {
                // Rd's model holds unit eigenvectors (B = V^T; the coefficients carry S).
                Eigen::MatrixXd unit = pca.B;
                for (Eigen::Index j = 0; j < unit.rows(); ++j) {
                    const double n = unit.row(j).norm();
                    if (n > 0)
                        unit.row(j) /= n;
                }
                store(unit, 0, 0, 3);
            } else {
                store(pca.B, 0, 0, 3);
            }
        } else {
            for (int c = 0; c < 3; ++c) {
                const Eigen::MatrixXd M = ycc.middleCols(c * B2, B2);
                const auto pca = relume::computePca(M, s.k, s.pca);
                store(pca.B, c * s.k, c, 1);
            }
        }
    }
    if (progress)
        progress("eigenimage reference", 1.0);
    return ref;
}

} // namespace relume::ui
