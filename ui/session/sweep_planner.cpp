#include "session/sweep_planner.h"

#include <algorithm>
#include <cmath>

namespace relume::ui {

std::vector<SweepAxis> sweepAxes(const relume::EncodeSettings& s) {
    if (s.profile == relume::Profile::Rd)
        return {SweepAxis::K, SweepAxis::Quality};
    return {SweepAxis::K, SweepAxis::RateEigen, SweepAxis::RateCoeff};
}

std::vector<double> sweepValues(SweepAxis axis, int maxK) {
    switch (axis) {
    case SweepAxis::K: {
        std::vector<double> v;
        for (int k : {1, 2, 3, 4, 6, 8, 10, 12, 16, 20, 24, 32})
            if (k <= maxK)
                v.push_back(k);
        return v;
    }
    case SweepAxis::RateEigen:
        return {0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0};
    case SweepAxis::RateCoeff:
        return {1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0};
    case SweepAxis::Quality:
        return {24.0, 28.0, 32.0, 35.0, 38.0, 41.0, 44.0, 48.0, 52.0};
    }
    return {};
}

std::vector<double> sweepValues(const relume::EncodeSettings& s, SweepAxis axis, int maxK) {
    return sweepValues(axis, s.profile == relume::Profile::Rd ? maxK - 1 : maxK);
}

double axisValue(const relume::EncodeSettings& s, SweepAxis axis) {
    switch (axis) {
    case SweepAxis::K:
        return s.k;
    case SweepAxis::RateEigen:
        return s.rates.eigen;
    case SweepAxis::RateCoeff:
        return s.rates.coeff;
    case SweepAxis::Quality:
        return s.quality;
    }
    return 0;
}

relume::EncodeSettings withAxisValue(relume::EncodeSettings s, SweepAxis axis, double value) {
    switch (axis) {
    case SweepAxis::K:
        s.k = int(std::lround(value));
        break;
    case SweepAxis::RateEigen:
        s.rates.eigen = value;
        break;
    case SweepAxis::RateCoeff:
        s.rates.coeff = value;
        break;
    case SweepAxis::Quality:
        s.quality = value;
        break;
    }
    return s;
}

const char* axisName(SweepAxis axis) {
    switch (axis) {
    case SweepAxis::K:
        return "k";
    case SweepAxis::RateEigen:
        return "R_B";
    case SweepAxis::RateCoeff:
        return "R_A";
    case SweepAxis::Quality:
        return "quality";
    }
    return "";
}

std::vector<int> coarseToFineOrder(int n) {
    std::vector<int> order;
    if (n <= 0)
        return order;
    std::vector<bool> seen(size_t(n), false);
    auto add = [&](int i) {
        if (i >= 0 && i < n && !seen[size_t(i)]) {
            seen[size_t(i)] = true;
            order.push_back(i);
        }
    };
    add(0);
    add(n - 1);
    // Breadth-first bisection of the intervals between visited points.
    std::vector<std::pair<int, int>> spans{{0, n - 1}};
    while (!spans.empty()) {
        std::vector<std::pair<int, int>> next;
        for (auto [a, b] : spans) {
            if (b - a < 2)
                continue;
            const int mid = (a + b) / 2;
            add(mid);
            next.push_back({a, mid});
            next.push_back({mid, b});
        }
        spans = std::move(next);
    }
    return order;
}

std::optional<PlannedPoint> nextSweepPoint(const relume::EncodeSettings& current, int maxK,
                                           const std::function<bool(const QString&)>& done) {
    // Per axis: how many points are done and the first missing one in coarse-to-fine order.
    std::optional<PlannedPoint> best;
    int bestDone = 1 << 30;
    for (const SweepAxis axis : sweepAxes(current)) {
        const auto values = sweepValues(current, axis, maxK);
        int doneCount = 0;
        std::optional<PlannedPoint> first;
        for (int i : coarseToFineOrder(int(values.size()))) {
            auto s = withAxisValue(current, axis, values[size_t(i)]);
            if (done(settingsKey(s)))
                ++doneCount;
            else if (!first)
                first = PlannedPoint{axis, values[size_t(i)], s};
        }
        if (first && doneCount < bestDone) {
            best = first;
            bestDone = doneCount;
        }
    }
    return best;
}

} // namespace relume::ui
