// The rates of a bundle's three coded streams under profile paper, and the channel split of a
// plane stream's rate: the one definition the encoder, the bench's stage sweeps and the
// studio's plane summaries share.
#pragma once

namespace relume {

// The three rates as one value, under one name from the command line (--rmean, --rb, --ra) to
// the stream coders: EncodeSettings::rates, EncodeStats::rates (coded), BundleSettings::rates
// (META), passed on whole by the encoder's stages and the rate split.
struct StreamRates {
    double mean = 3.0;  // bits per mean-image pixel, averaged over Y, Cr, Cb (channelRate)
    double eigen = 3.0; // R_B: bits per eigenimage pixel, averaged over Y, Cr, Cb (channelRate)
    double coeff = 4.0; // R_A: bits per relighting coefficient
};

// A plane stream's (mean image, eigenimages) rate per channel: R_Y : R_Cr : R_Cb = 2 : 1 : 1
// with their mean the stream's rate. channel: 0 Y, 1 Cr, 2 Cb (plane i of a stream is i % 3).
constexpr double channelRate(double streamRate, int channel) {
    return streamRate * (channel == 0 ? 1.5 : 0.75);
}

} // namespace relume
