#include "relume/pca_reference.h"

#include "pca/block_decomposition.h"
#include "util/serial_progress.h"

#include <atomic>

namespace relume {

Result<PcaReference> computePcaReference(const DataSet& data, const EncodeSettings& requested,
                                         const ProgressFn& progress) {
    RELUME_TRY(validateSettings(requested));
    const ImageStack& st = data.stack;
    if (st.count <= 0 || st.width <= 0 || st.height <= 0)
        return Status::error(ErrorCode::BadInput, "the data set holds no images");
    const EncodeSettings settings = resolveSettings(requested, st.count);
    // The header as EncoderSession::encode builds it (what decomposeBlocks reads).
    Model h = detail::pcaHeader(settings, st);
    const int blocks = h.layout.count();
    std::atomic<int> done{0};
    detail::SerialProgress rep(progress); // called from the worker threads
    bool cancelled = false;
    detail::Decomposition d = detail::decomposeBlocks(
        data, h, settings, [&] { return rep.report("pca", double(++done) / blocks); }, cancelled);
    if (cancelled || rep.cancelled())
        return Status::error(ErrorCode::Cancelled, "cancelled");
    PcaReference r;
    r.components = h.components();
    r.paddedWidth = h.layout.paddedWidth;
    r.paddedHeight = h.layout.paddedHeight;
    r.block = h.layout.block;
    r.eigenYcc = std::move(d.eigenYcc);
    return r;
}

} // namespace relume
