// The rate split: how a bit budget is shared between the bundle's streams (mean image,
// eigenimages, coefficients). Each stream is probed at two rates R0 < R1, giving its coded bits
// and the squared error it leaves in the images at both. The bits are taken as linear in the
// rate; the error as a floor plus quantisation noise falling 6 dB per bit, or, where the probes
// fall faster than that, as exponential at the decay they show. The split gives every stream
// the same slope -dD/dbit (the Lagrangian optimum: no bit moved from one stream to another
// lowers the error) with the total bits equal to the budget, unless that slope would fall below
// 1/1000 of the average error per bit: bits that buy next to nothing are not spent (a stream
// that carries nothing is not fed the budget the others cannot use). The fit is local: a
// stream's rate stays within 3 bits of its probes.
#pragma once

#include "relume/stream_rates.h"

#include <vector>

namespace relume::detail {

struct StreamProbe {
    double rate0 = 0, bits0 = 0, error0 = 0; // at the lower rate
    double rate1 = 0, bits1 = 0, error1 = 0; // at the higher rate
};

struct BalancedRates {
    std::vector<double> rates; // per stream
    double slope = 0;          // the common -dD/dbit (0 when no stream could be balanced)
    double bits = 0;           // the model's bits at these rates
};

// Streams whose probe shows no gain (error1 >= error0, bits1 <= bits0, or no error) keep rate0
// and count bits0 against the budget. Rates are clamped to [minRate, maxRate] as well.
BalancedRates splitRates(const std::vector<StreamProbe>& streams, double budgetBits, double minRate,
                         double maxRate);

// The bundle's three streams by name: splitRates over the mean image, the eigenimages and the
// coefficients.
struct StreamProbes {
    StreamProbe mean, eigen, coeff;
};
struct BalancedStreamRates {
    StreamRates rates;
    double slope = 0; // as BalancedRates
};
BalancedStreamRates splitStreamRates(const StreamProbes& probes, double budgetBits, double minRate,
                                     double maxRate);

} // namespace relume::detail
