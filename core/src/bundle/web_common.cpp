#include "bundle/web_common.h"

#include <cstdio>

namespace relume::detail {

std::string num(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", std::isfinite(v) ? v : 0.0);
    return buf;
}

std::pair<float, float> planeRange(std::vector<float> v) {
    if (v.empty())
        return {0.f, 1.f};
    const size_t n = v.size();
    const size_t lo = size_t(0.0002 * double(n)), hi = std::min(n - 1, size_t(0.9998 * double(n)));
    std::nth_element(v.begin(), v.begin() + lo, v.end());
    const float a = v[lo];
    std::nth_element(v.begin(), v.begin() + hi, v.end());
    float b = v[hi];
    if (!(b > a + 1e-6f))
        b = a + 1e-6f;
    return {a, b};
}

Status checkReference(const WebReference& ref) {
    if (ref.width <= 0 || ref.height <= 0 || ref.count <= 0 ||
        ref.rgb.size() != ref.pixels() * size_t(ref.count) * 3 ||
        ref.directions.size() != size_t(ref.count))
        return Status::error(ErrorCode::InvalidArgument, "empty or inconsistent relit images");
    return Status::ok();
}

} // namespace relume::detail
