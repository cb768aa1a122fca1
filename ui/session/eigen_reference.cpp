#include "session/eigen_reference.h"

#include "relume/pca_reference.h"

#include <cmath>

namespace relume::ui {

relume::Result<EigenReference> computeEigenReference(const relume::DataSet& data,
                                                     const relume::EncodeSettings& requested,
                                                     const relume::ProgressFn& progress) {
    const auto& st = data.stack;
    if (st.count <= 0 || st.width <= 0 || st.height <= 0)
        return relume::Status::error(relume::ErrorCode::InvalidArgument,
                                     "eigenimage reference: the data set is empty");
    // The core's block PCA (the encoder's first stage, parallel over blocks).
    relume::ProgressFn stage;
    if (progress)
        stage = [&progress](std::string_view, double f) {
            return progress("eigenimage reference", f);
        };
    auto pca = relume::computePcaReference(data, requested, stage);
    if (!pca)
        return pca.status();
    relume::PcaReference& r = pca.value();
    EigenReference ref;
    ref.key = pcaKey(requested);
    ref.components = r.components;
    ref.paddedWidth = r.paddedWidth;
    ref.paddedHeight = r.paddedHeight;
    ref.eigenYcc = std::move(r.eigenYcc);
    const relume::EncodeSettings s = relume::resolveSettings(requested, st.count);
    if (s.profile == relume::Profile::Rd && s.color == relume::ColorMode::Mixed) {
        // Rd's model holds unit eigenvectors (B = V^T; the coefficients carry S): each block's
        // component, its Y Cr Cb patch as one vector, scaled to unit length.
        const int B = r.block, pw = r.paddedWidth;
        const size_t plane = size_t(pw) * r.paddedHeight;
        const int bx = pw / B, by = r.paddedHeight / B;
        for (int j = 0; j < ref.components; ++j)
            for (int b = 0; b < bx * by; ++b) {
                const int x0 = (b % bx) * B, y0 = (b / bx) * B;
                auto at = [&](int c, int y, int x) -> float& {
                    return ref.eigenYcc[(size_t(j) * 3 + c) * plane + size_t(y0 + y) * pw + x0 + x];
                };
                double n2 = 0;
                for (int c = 0; c < 3; ++c)
                    for (int y = 0; y < B; ++y)
                        for (int x = 0; x < B; ++x)
                            n2 += double(at(c, y, x)) * at(c, y, x);
                if (!(n2 > 0))
                    continue;
                const float inv = float(1.0 / std::sqrt(n2));
                for (int c = 0; c < 3; ++c)
                    for (int y = 0; y < B; ++y)
                        for (int x = 0; x < B; ++x)
                            at(c, y, x) *= inv;
            }
    }
    if (progress)
        progress("eigenimage reference", 1.0);
    return ref;
}

} // namespace relume::ui
