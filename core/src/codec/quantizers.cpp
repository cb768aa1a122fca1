// Lloyd-Max design on sorted training samples (cell sums from prefix sums, so one iteration
// costs O(L log N)) and the uniform mid-tread quantiser.
#include "codec/quantizers.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace relume {

int LloydMaxQuantizer::quantize(float x) const {
    // Index of the nearest level: the number of cell boundaries (midpoints) below x. Ties go to
    // the lower level; NaN compares false everywhere and maps to the top cell.
    int lo = 0, hi = int(levels.size()) - 1;
    while (lo < hi) {
        const int mid = (lo + hi) / 2;
        const float boundary = 0.5f * (levels[size_t(mid)] + levels[size_t(mid) + 1]);
        if (x <= boundary)
            hi = mid;
        else
            lo = mid + 1;
    }
    return std::max(lo, 0);
}

namespace {

// Training set sorted and centred on its mean (so the sums of squares keep their precision
// for sources far from zero, e.g. DC), with prefix sums of x and x^2.
struct SortedSamples {
    std::vector<double> x; // ascending, centred
    std::vector<double> s1, s2;
    double offset = 0;

    explicit SortedSamples(std::span<const float> samples) {
        x.reserve(samples.size());
        for (float v : samples)
            if (std::isfinite(v))
                x.push_back(v);
        if (x.empty())
            return;
        std::sort(x.begin(), x.end());
        double sum = 0;
        for (double v : x)
            sum += v;
        offset = sum / double(x.size());
        s1.assign(x.size() + 1, 0);
        s2.assign(x.size() + 1, 0);
        for (size_t i = 0; i < x.size(); ++i) {
            x[i] -= offset;
            s1[i + 1] = s1[i] + x[i];
            s2[i + 1] = s2[i] + x[i] * x[i];
        }
    }
    size_t size() const { return x.size(); }
    // Squared error of the samples [a, b) about `level`.
    double distortion(size_t a, size_t b, double level) const {
        const double n = double(b - a), m1 = s1[b] - s1[a], m2 = s2[b] - s2[a];
        return std::max(0.0, m2 - 2 * level * m1 + n * level * level);
    }
    double centroid(size_t a, size_t b) const { return (s1[b] - s1[a]) / double(b - a); }
};

} // namespace

LloydMaxQuantizer designLloydMax(std::span<const float> samples, int levels, int maxIterations) {
    LloydMaxQuantizer q;
    const SortedSamples data(samples);
    const size_t n = data.size();
    levels = std::max(levels, 1);
    if (n == 0) {
        q.levels = {0.0f};
        return q;
    }
    const std::vector<double>& x = data.x;

    // Few distinct values: one level per value, exact.
    std::vector<double> distinct;
    for (size_t i = 0; i < n && distinct.size() <= size_t(levels); ++i)
        if (distinct.empty() || x[i] != distinct.back())
            distinct.push_back(x[i]);
    if (distinct.size() <= size_t(levels)) {
        for (double v : distinct)
            q.levels.push_back(float(v + data.offset));
        return q;
    }

    const size_t L = size_t(levels);
    std::vector<double> level(L);
    for (size_t i = 0; i < L; ++i)
        level[i] = x[std::min(n - 1, size_t((double(i) + 0.5) * double(n) / double(L)))];

    std::vector<size_t> start(L + 1); // cell i holds samples [start[i], start[i+1])
    std::vector<double> cellDist(L);
    double previous = std::numeric_limits<double>::infinity();
    for (int iter = 0; iter < std::max(maxIterations, 1); ++iter) {
        std::sort(level.begin(), level.end());
        // Cells: nearest level, ties to the lower one (as quantize() does).
        start[0] = 0;
        start[L] = n;
        for (size_t i = 1; i < L; ++i) {
            const double boundary = 0.5 * (level[i - 1] + level[i]);
            start[i] = size_t(std::upper_bound(x.begin(), x.end(), boundary) - x.begin());
            start[i] = std::max(start[i], start[i - 1]);
        }
        double total = 0;
        for (size_t i = 0; i < L; ++i) {
            cellDist[i] =
                start[i] < start[i + 1] ? data.distortion(start[i], start[i + 1], level[i]) : 0;
            total += cellDist[i];
        }
        // Centroid update; empty cells are re-seeded by splitting the worst cell in two.
        struct Cell {
            size_t a, b;
            double dist;
        };
        std::vector<Cell> cells;
        size_t empty = 0;
        for (size_t i = 0; i < L; ++i) {
            if (start[i] < start[i + 1])
                cells.push_back({start[i], start[i + 1], cellDist[i]});
            else
                ++empty;
        }
        for (size_t e = 0; e < empty; ++e) {
            // With more distinct values than levels some cell always holds two distinct values.
            size_t worst = cells.size();
            for (size_t i = 0; i < cells.size(); ++i)
                if (x[cells[i].a] != x[cells[i].b - 1] &&
                    (worst == cells.size() || cells[i].dist > cells[worst].dist))
                    worst = i;
            if (worst == cells.size())
                break;
            const size_t a = cells[worst].a, b = cells[worst].b;
            // Split near the median, between two distinct values so both halves are non-empty.
            size_t mid = a + (b - a) / 2;
            while (mid > a && x[mid - 1] == x[mid])
                --mid;
            if (mid == a) {
                mid = a + (b - a) / 2;
                while (mid < b && x[mid - 1] == x[mid])
                    ++mid;
            }
            cells[worst] = {a, mid, data.distortion(a, mid, data.centroid(a, mid))};
            cells.push_back({mid, b, data.distortion(mid, b, data.centroid(mid, b))});
        }
        if (cells.size() == L)
            for (size_t i = 0; i < L; ++i)
                level[i] = data.centroid(cells[i].a, cells[i].b);
        if (empty == 0 &&
            (total == 0 || (std::isfinite(previous) && previous - total <= 1e-6 * previous)))
            break;
        previous = total;
    }
    std::sort(level.begin(), level.end());
    q.levels.resize(L);
    for (size_t i = 0; i < L; ++i)
        q.levels[i] = float(level[i] + data.offset);
    return q;
}

// ---------------------------------------------------------------------------------------------

UniformQuantizer UniformQuantizer::forRate(double maxAbs, double rate) {
    UniformQuantizer u;
    if (!(maxAbs > 0) || !std::isfinite(maxAbs) || !(rate > 0))
        return u; // step 1, maxIndex 0: everything quantises to 0
    // 2^R levels per side; past the index cap the step grows so the range still covers maxAbs.
    const double perSide =
        rate >= 14 ? double(kMaxIndex) : std::min(std::exp2(rate), double(kMaxIndex));
    u.maxIndex = std::min(kMaxIndex, int(std::ceil(perSide)));
    u.step = maxAbs / perSide;
    if (!(u.step > 0) || !std::isfinite(u.step)) {
        u.step = 1.0;
        u.maxIndex = 0;
    }
    return u;
}

int UniformQuantizer::quantize(double x) const {
    if (!(std::abs(x) <= std::numeric_limits<double>::max()) || maxIndex == 0)
        return 0;
    const double q = std::round(x / step);
    if (q > maxIndex)
        return maxIndex;
    if (q < -maxIndex)
        return -maxIndex;
    return int(q);
}

} // namespace relume
