// libFuzzer target: the bundle reader (framing, META, MEAN/EIGN part lists, plane and
// coefficient decoders) and, when a mutated bundle still decodes, reconstruction and relighting.
// Each input is read twice: as given (exercises magic, sizes and checksums) and with every
// checksum recomputed (so the mutation reaches the decoders behind the CRCs).
#include "fuzz_util.h"

#include "relume/bundle.h"
#include "relume/relight.h"

#include <memory>

using namespace relume;

namespace {

void exercise(const std::vector<uint8_t>& bytes) {
    (void)readBundleInfo(bytes);
    auto model = decodeBundle(bytes, 1);
    if (!model)
        return;
    // A decode that succeeds must give a usable model; keep the work per input small.
    const Model& m = *model;
    if (m.planeSize() * size_t(m.components() + 1) > (size_t(1) << 20) || m.count > 4096)
        return;
    if (!fuzz::allFinite(m.coeff) || !fuzz::allFinite(m.meanRgb) || !fuzz::allFinite(m.eigenRgb))
        __builtin_trap(); // the decoders promise finite values
    (void)m.reconstruct(m.count - 1);
    auto shared = std::make_shared<const Model>(std::move(*model));
    RelightEngine engine(shared);
    const Light lights[2] = {{Eigen::Vector3d(0.3, 0.2, 0.9).normalized(), 1.0, {1, 1, 1}},
                             {Eigen::Vector3d(-0.9, 0.1, 0.1).normalized(), 0.5, {1, 0.5, 0.2}}};
    (void)engine.relight(lights, 1);
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::vector<uint8_t> raw(data, data + size);
    exercise(raw);
    std::vector<uint8_t> fixed = raw;
    fuzz::fixChecksums(fixed);
    if (fixed != raw)
        exercise(fixed);
    return 0;
}
