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

void RelightEngine::render(const LightCombination& comb, ImageF& out, int threads) const {
    const Model& m = *model_;
    const BlockLayout& L = m.layout;
    const int nc = m.components(), blocks = L.count(), pw = L.paddedWidth, B = L.block;
    const size_t ps = m.planeSize();
    if (out.width != L.width || out.height != L.height || out.channels != 3 ||
        out.data.size() != size_t(L.width) * L.height * 3) {
        out.width = L.width;
        out.height = L.height;
        out.channels = 3;
        out.data.resize(size_t(L.width) * L.height * 3); // every value is written below
    }
    if (out.data.empty())
        return;
    // RGB interleaved, 4-wide vectors: a per-channel weight repeats every 12 floats.
    constexpr int kPeriod = 12;
    struct Term {
        const float* eigen; // the component's RGB plane
        float weight[kPeriod];
    };
    const bool hasCoeff = comb.coeff.size() >= size_t(3) * nc * blocks;
    parallelFor(L.blocksY, threads, [&](int by, int) {
        // This block row's terms: per block, the components its rank keeps (a dropped
        // component has zero coefficients and zero eigenimage there: it costs nothing).
        std::vector<Term> terms;
        std::vector<int> first(size_t(L.blocksX) + 1, 0);
        terms.reserve(size_t(L.blocksX) * nc);
        for (int bx = 0; bx < L.blocksX; ++bx) {
            const int b = by * L.blocksX + bx;
            for (int j = 0; j < nc && hasCoeff; ++j) {
                const int group = m.k > 0 ? j / m.k : 0, order = m.k > 0 ? j % m.k : 0;
                if (order >= m.rankOf(group, b))
                    continue;
                Term t;
                t.eigen = &m.eigenRgb[size_t(j) * ps * 3];
                for (int i = 0; i < kPeriod; ++i)
                    t.weight[i] = comb.coeff[(size_t(i % 3) * nc + j) * blocks + b];
                terms.push_back(t);
            }
            first[size_t(bx) + 1] = int(terms.size());
        }
        float meanWeight[kPeriod];
        for (int i = 0; i < kPeriod; ++i)
            meanWeight[i] = comb.meanWeight[i % 3];
        // Row by row (every plane read as a forward stream), block by block: the mean, then
        // the block's terms in component order.
        const int y0 = by * B, y1 = std::min(L.height, y0 + B);
        for (int y = y0; y < y1; ++y) {
            float* rowOut = &out.data[size_t(y) * L.width * 3];
            const size_t rowIn = size_t(y) * pw * 3;
            for (int bx = 0; bx < L.blocksX; ++bx) {
                const int x0 = bx * B, n = 3 * (std::min(L.width, x0 + B) - x0);
                float* dst = rowOut + size_t(x0) * 3;
                const size_t at = rowIn + size_t(x0) * 3;
                const float* mean = m.meanRgb.data() + at;
                const int whole = n - n % kPeriod;
                for (int i = 0; i < whole; i += kPeriod)
                    for (int t = 0; t < kPeriod; ++t)
                        dst[i + t] = meanWeight[t] * mean[i + t];
                for (int i = whole; i < n; ++i)
                    dst[i] = meanWeight[i % kPeriod] * mean[i];
                for (int e = first[size_t(bx)]; e < first[size_t(bx) + 1]; ++e) {
                    const Term& term = terms[size_t(e)];
                    const float* eig = term.eigen + at;
                    for (int i = 0; i < whole; i += kPeriod)
                        for (int t = 0; t < kPeriod; ++t)
                            dst[i + t] += term.weight[t] * eig[i + t];
                    for (int i = whole; i < n; ++i)
                        dst[i] += term.weight[i % kPeriod] * eig[i];
                }
            }
        }
    });
}

ImageF RelightEngine::render(const LightCombination& comb, int threads) const {
    ImageF out;
    render(comb, out, threads);
    return out;
}

ImageF RelightEngine::relight(std::span<const Light> lights, int threads) const {
    return render(combine(lights), threads);
}

void RelightEngine::relight(std::span<const Light> lights, ImageF& out, int threads) const {
    render(combine(lights), out, threads);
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
