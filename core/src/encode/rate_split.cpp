#include "encode/rate_split.h"

#include <algorithm>
#include <cmath>

namespace relume::detail {

namespace {

// How far beyond its probes a stream's rate may move: the fit is local.
constexpr double kMaxMove = 3.0;
constexpr double kMinSlopeFraction = 1e-3;

// Error D(R) = floor + q exp(-decay (R - r0)), bits linear in R.
struct StreamModel {
    bool usable = false;
    double r0 = 0, b0 = 0, q = 0;
    double beta = 0;       // bits per unit rate
    double decay = 0;      // per bit
    double lo = 0, hi = 0; // the rates the fit is trusted over
};

StreamModel fit(const StreamProbe& p, double minRate, double maxRate) {
    StreamModel m;
    m.r0 = p.rate0;
    m.b0 = p.bits0;
    const double dr = p.rate1 - p.rate0;
    if (!(dr > 0) || !(p.bits1 > p.bits0) || !(p.error0 > 0) || !(p.error1 >= 0) ||
        !(p.error1 < p.error0) || !std::isfinite(p.error0) || !std::isfinite(p.bits1))
        return m;
    m.beta = (p.bits1 - p.bits0) / dr;
    // Quantisation noise falls 6 dB per bit (decay 2 ln 2). Error falling slower than that has
    // a floor this stream's rate cannot remove (another stream's error, or float precision):
    // fit floor + noise at 6 dB per bit. Error falling faster (sparse sources coded to zero at
    // low rates) is taken as it is: all noise, at the decay measured.
    const double c = 2.0 * std::log(2.0), g = std::exp(-c * dr);
    const double noise = (p.error0 - p.error1) / (1.0 - g);
    if (noise <= p.error0) {
        m.q = noise;
        m.decay = c;
    } else {
        m.q = p.error0;
        m.decay = p.error1 > 0 ? std::log(p.error0 / p.error1) / dr : c;
        m.decay = std::max(m.decay, c);
    }
    m.lo = std::max(minRate, p.rate0 - kMaxMove);
    m.hi = std::min(maxRate, p.rate1 + kMaxMove);
    m.usable = m.q > 0 && m.lo <= m.hi;
    return m;
}

// The rate at which the stream's slope -dD/dbit = decay q exp(-decay (R - r0)) / beta equals
// `slope`, within the rates the fit is trusted over.
double rateAt(const StreamModel& m, double slope) {
    const double r = m.r0 + std::log(m.decay * m.q / (m.beta * slope)) / m.decay;
    return std::clamp(r, m.lo, m.hi);
}

double bitsAt(const StreamModel& m, double rate) {
    return std::max(0.0, m.b0 + m.beta * (rate - m.r0));
}

} // namespace

BalancedRates splitRates(const std::vector<StreamProbe>& streams, double budgetBits, double minRate,
                         double maxRate) {
    BalancedRates out;
    std::vector<StreamModel> models;
    double fixedBits = 0, lo = INFINITY, hi = 0, error = 0, bits = 0;
    for (const StreamProbe& p : streams) {
        if (std::isfinite(p.error0) && p.error0 > 0)
            error += p.error0;
        if (std::isfinite(p.bits0) && p.bits0 > 0)
            bits += p.bits0;
        models.push_back(fit(p, minRate, maxRate));
        const StreamModel& m = models.back();
        out.rates.push_back(p.rate0);
        if (!m.usable) {
            fixedBits += p.bits0;
            continue;
        }
        const double s0 = m.decay * m.q / m.beta; // the slope at rate0
        lo = std::min(lo, s0);
        hi = std::max(hi, s0);
    }
    if (!(hi > 0))
        return out;
    auto total = [&](double slope) {
        double b = fixedBits;
        for (const StreamModel& m : models)
            if (m.usable)
                b += bitsAt(m, rateAt(m, slope));
        return b;
    };
    // Bits fall as the slope rises: bisect log(slope) over a range wide enough for any clamp.
    // A bit that buys less than kMinSlopeFraction of the average error per bit is not worth
    // spending, budget or not: when the streams that still gain are at their bounds, the budget
    // is left partly unspent rather than poured into a stream that carries nothing.
    const double floorSlope = bits > 0 ? kMinSlopeFraction * error / bits : 0.0;
    double a = std::log(lo) - 60.0, b = std::log(hi) + 60.0;
    if (floorSlope > 0 && total(floorSlope) <= budgetBits) {
        a = b = std::log(floorSlope);
    } else if (floorSlope > 0) {
        a = std::max(a, std::log(floorSlope));
    }
    for (int i = 0; i < 200 && a < b; ++i) {
        const double mid = 0.5 * (a + b);
        if (total(std::exp(mid)) > budgetBits)
            a = mid;
        else
            b = mid;
    }
    out.slope = std::exp(b);
    for (size_t i = 0; i < models.size(); ++i)
        if (models[i].usable)
            out.rates[i] = rateAt(models[i], out.slope);
    out.bits = total(out.slope);
    return out;
}

BalancedStreamRates splitStreamRates(const StreamProbes& probes, double budgetBits, double minRate,
                                     double maxRate) {
    const BalancedRates split =
        splitRates({probes.mean, probes.eigen, probes.coeff}, budgetBits, minRate, maxRate);
    BalancedStreamRates out;
    out.rates = {split.rates[0], split.rates[1], split.rates[2]};
    out.slope = split.slope;
    return out;
}

} // namespace relume::detail
