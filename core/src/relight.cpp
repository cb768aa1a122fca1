#include "relume/relight.h"

#include "relume/parallel.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace relume {

RelightEngine::RelightEngine(std::shared_ptr<const Model> model)
    : model_(std::move(model)), interp_(model_->directions, model_->grid) {}

LightCombination RelightEngine::combine(std::span<const Light> lights) const {
    const Model& m = *model_;
    const int nc = m.components(), blocks = m.layout.count();
    // First the weight of every sample per RGB channel, then one pass over the coefficients.
    std::vector<double> sampleWeight(size_t(m.count) * 3, 0.0);
    std::vector<int> used;
    for (const Light& l : lights) {
        if (!(l.intensity != 0) || l.dir.norm() < 1e-12)
            continue;
        for (const SampleWeight& sw : interp_.weights(l.dir.normalized())) {
            for (int c = 0; c < 3; ++c) {
                double& w = sampleWeight[size_t(sw.sample) * 3 + c];
                if (w == 0 && c == 0)
                    used.push_back(sw.sample);
                w += sw.weight * l.intensity * l.color[c];
            }
        }
    }
    LightCombination out;
    out.coeff.assign(size_t(3) * nc * blocks, 0.0f);
    std::vector<double> acc(size_t(3) * nc * blocks, 0.0);
    std::sort(used.begin(), used.end());
    used.erase(std::unique(used.begin(), used.end()), used.end());
    for (int s : used) {
        for (int c = 0; c < 3; ++c) {
            const double w = sampleWeight[size_t(s) * 3 + c];
            out.meanWeight[c] += float(w);
            if (w == 0)
                continue;
            const float* src = m.coeff.data() + size_t(s) * nc * blocks;
            double* dst = acc.data() + size_t(c) * nc * blocks;
            for (size_t i = 0; i < size_t(nc) * blocks; ++i)
                dst[i] += w * src[i];
        }
    }
    for (size_t i = 0; i < acc.size(); ++i)
        out.coeff[i] = float(acc[i]);
    return out;
}

ImageF RelightEngine::render(const LightCombination& comb, int threads) const {
    const Model& m = *model_;
    const BlockLayout& L = m.layout;
    const int nc = m.components(), blocks = L.count(), pw = L.paddedWidth;
    const size_t ps = m.planeSize();
    ImageF out(L.width, L.height, 3);
    parallelFor(L.height, threads, [&](int y, int) {
        float* dst = &out.data[size_t(y) * L.width * 3];
        const float* mean = &m.meanRgb[size_t(y) * pw * 3];
        for (int x = 0; x < L.width; ++x)
            for (int c = 0; c < 3; ++c)
                dst[x * 3 + c] = comb.meanWeight[c] * mean[x * 3 + c];
        const int rowBlock = (y / L.block) * L.blocksX;
        for (int j = 0; j < nc; ++j) {
            const float* eig = &m.eigenRgb[(size_t(j) * ps + size_t(y) * pw) * 3];
            const float* kr = &comb.coeff[(size_t(0) * nc + j) * blocks + rowBlock];
            const float* kg = &comb.coeff[(size_t(1) * nc + j) * blocks + rowBlock];
            const float* kb = &comb.coeff[(size_t(2) * nc + j) * blocks + rowBlock];
            for (int x = 0; x < L.width; ++x) {
                const int bx = x / L.block;
                dst[x * 3 + 0] += kr[bx] * eig[x * 3 + 0];
                dst[x * 3 + 1] += kg[bx] * eig[x * 3 + 1];
                dst[x * 3 + 2] += kb[bx] * eig[x * 3 + 2];
            }
        }
    });
    return out;
}

ImageF RelightEngine::relight(std::span<const Light> lights, int threads) const {
    return render(combine(lights), threads);
}

bool parseLight(const std::string& text, Light& out, std::string& error) {
    std::vector<double> v;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        try {
            size_t used = 0;
            v.push_back(std::stod(item, &used));
            if (used != item.size())
                throw std::invalid_argument(item);
        } catch (...) {
            error = "bad number '" + item + "' in light '" + text + "'";
            return false;
        }
    }
    if (v.size() != 3 && v.size() != 4 && v.size() != 7) {
        error = "a light is X,Y,Z[,INTENSITY[,R,G,B]]; got '" + text + "'";
        return false;
    }
    for (double d : v)
        if (!std::isfinite(d)) {
            error = "non-finite value in light '" + text + "'";
            return false;
        }
    Light l;
    l.dir = Eigen::Vector3d(v[0], v[1], v[2]);
    if (l.dir.norm() < 1e-12) {
        error = "light direction is the zero vector: '" + text + "'";
        return false;
    }
    l.dir.normalize();
    if (v.size() >= 4)
        l.intensity = v[3];
    if (v.size() == 7)
        l.color = Eigen::Vector3d(v[4], v[5], v[6]);
    out = l;
    return true;
}

} // namespace relume
