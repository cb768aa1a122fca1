#include "relume/rate_control.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

namespace relume {

namespace {

constexpr int kMaxTrials = 10;
// The rates the studio's sliders span (and the balanced split's lower bound).
constexpr double kMinRate = kMinShiftedRate, kMaxRate = kMaxShiftedRate;
// The qualities an Rd search spans (dB), and a bit's worth of quality.
constexpr double kMinQuality = 10.0, kMaxQuality = 70.0, kDbPerBit = 6.02;

double mseOf(double psnr) {
    return 255.0 * 255.0 * std::pow(10.0, -psnr / 10.0);
}

struct Search {
    EncoderSession& session;
    EncodeSettings base;
    ProgressFn progress;
    RateControlResult out;
    // Auto's block, chosen once at the starting quality (the search walks one curve, not one
    // that switches blocks between trials); reported by every trial's result.
    BlockChoice block;

    bool rd() const { return base.profile == Profile::Rd; }
    // Under Rd one bit is 6.02 dB of quality; under Paper q shifts the three rates together.
    double qMin() const {
        if (rd())
            return (kMinQuality - base.quality) / kDbPerBit;
        // Every shift in [qMin, qMax] moves at least one rate (each clamps to the slider range
        // on its own), so the range is never empty, whatever the rates span.
        return kMinRate - std::max({base.rates.eigen, base.rates.coeff, base.rates.mean});
    }
    double qMax() const {
        if (rd())
            return (kMaxQuality - base.quality) / kDbPerBit;
        return kMaxRate - std::min({base.rates.eigen, base.rates.coeff, base.rates.mean});
    }
    EncodeSettings settingsFor(double q, bool evaluate) const {
        EncodeSettings s = base;
        if (rd()) {
            s.quality = std::clamp(base.quality + kDbPerBit * q, kMinQuality, kMaxQuality);
        } else {
            s.rates.eigen = std::clamp(base.rates.eigen + q, kMinRate, kMaxRate);
            s.rates.coeff = std::clamp(base.rates.coeff + q, kMinRate, kMaxRate);
            s.rates.mean = std::clamp(base.rates.mean + q, kMinRate, kMaxRate);
        }
        s.evaluate = evaluate;
        return s;
    }
    // Under Rd a target above what k components reach raises k (up to the samples - 1), and
    // the search starts again from the quality reached; false when k cannot rise.
    bool raiseK() {
        const int cap = session.data().count() - 1;
        if (!rd() || base.k >= cap)
            return false;
        base.k = std::min(cap, std::max(2 * base.k, base.k + 1));
        out.trials.clear();
        return true;
    }
    Result<RateTrial> run(double q, bool evaluate, EncodeResult* keep = nullptr) {
        const int n = int(out.trials.size());
        ProgressFn p;
        if (progress)
            p = [&](std::string_view stage, double f) {
                return progress(stage, std::min(0.99, (n + f) / kMaxTrials));
            };
        auto r = session.encode(settingsFor(q, evaluate), p);
        if (!r)
            return r.status();
        if (block.trial)
            r->stats.block = block;
        RateTrial t{q, r->stats.evaluated ? r->stats.metrics.psnr : 0.0, r->stats.bundleBytes};
        out.trials.push_back(t);
        if (keep)
            *keep = std::move(*r);
        return t;
    }
};

// Two trials nearest to `aim` by `key`, for the model fit.
template <class Key>
std::pair<RateTrial, RateTrial> nearestTwo(std::vector<RateTrial> t, double aim, Key key) {
    std::sort(t.begin(), t.end(), [&](const RateTrial& a, const RateTrial& b) {
        return std::abs(key(a) - aim) < std::abs(key(b) - aim);
    });
    return {t[0], t[1]};
}

Result<RateControlResult> searchPsnr(Search& s, double target) {
    const double aim = target - 0.1; // the smallest bundle lies at the low side of the window
    std::optional<std::pair<RateTrial, EncodeResult>> best;
    auto consider = [&](const RateTrial& t, EncodeResult&& r) {
        if (std::abs(t.psnr - target) <= kPsnrTolerance && (!best || t.bytes < best->first.bytes))
            best.emplace(t, std::move(r));
    };
    double q = 0;
    for (int i = 0; i < kMaxTrials; ++i) {
        EncodeResult r;
        auto t = s.run(q, true, &r);
        if (!t)
            return t.status();
        consider(*t, std::move(r));
        if (best && std::abs(best->first.psnr - aim) <= 0.1)
            break;
        double next;
        if (s.out.trials.size() == 1) {
            // First step: quantisation noise falls 6.02 dB per bit.
            next = q + (aim - t->psnr) / 6.02;
        } else {
            auto [a, b] = nearestTwo(s.out.trials, aim, [](const RateTrial& x) { return x.psnr; });
            const double ea = std::exp2(-2 * a.q), eb = std::exp2(-2 * b.q);
            const double Q = (mseOf(a.psnr) - mseOf(b.psnr)) / (ea - eb);
            const double T = mseOf(a.psnr) - Q * ea;
            const double want = mseOf(aim);
            if (std::abs(a.q - b.q) < 1e-9 || !(Q > 0)) {
                next = a.q + (aim - a.psnr) / 6.02; // model unusable: the plain 6 dB/bit step
            } else if (want <= T) {
                // The truncation error alone exceeds the target's error: more components.
                if (s.raiseK()) {
                    q = 0;
                    continue;
                }
                next = s.qMax();
            } else {
                next = -0.5 * std::log2((want - T) / Q);
            }
        }
        next = std::clamp(next, s.qMin(), s.qMax());
        const bool tried =
            std::any_of(s.out.trials.begin(), s.out.trials.end(),
                        [&](const RateTrial& x) { return std::abs(x.q - next) < 1e-3; });
        if (tried && !best && next >= s.qMax() - 1e-3 && s.raiseK()) {
            q = 0; // from the base quality again, with more components
            continue;
        }
        if (tried) {
            if (!best)
                s.out.note = next >= s.qMax() - 1e-3
                                 ? "the target is above what k = " + std::to_string(s.base.k) +
                                       " components reach at the highest rates; raise --k"
                                 : "the target is below what the lowest rates give";
            break;
        }
        q = next;
    }
    if (best) {
        s.out.reached = true;
        s.out.settings = s.settingsFor(best->first.q, true);
        s.out.result = std::move(best->second);
        return std::move(s.out);
    }
    // Not reached: return the closest trial.
    auto [a, b] = nearestTwo(s.out.trials.size() > 1
                                 ? s.out.trials
                                 : std::vector<RateTrial>{s.out.trials[0], s.out.trials[0]},
                             target, [](const RateTrial& x) { return x.psnr; });
    (void)b;
    EncodeResult r;
    auto t = s.run(a.q, true, &r);
    if (!t)
        return t.status();
    if (s.out.note.empty())
        s.out.note = "no trial landed within 0.3 dB of the target";
    s.out.settings = s.settingsFor(a.q, true);
    s.out.result = std::move(r);
    return std::move(s.out);
}

Result<RateControlResult> searchSize(Search& s, double target) {
    const double aim = target * (1.0 - kSizeTolerance / 2);
    auto inWindow = [&](const RateTrial& t) {
        return double(t.bytes) <= target && double(t.bytes) >= target * (1.0 - kSizeTolerance);
    };
    std::optional<RateTrial> best; // the largest bundle under the target: the best PSNR
    double q = 0;
    // Bytes ~ proportional to the rate (under Rd, about 2 bits a value where it matters).
    const double meanRate =
        s.rd() ? 2.0 : (s.base.rates.eigen + s.base.rates.coeff + s.base.rates.mean) / 3.0;
    for (int i = 0; i < kMaxTrials; ++i) {
        auto t = s.run(q, false);
        if (!t)
            return t.status();
        if (double(t->bytes) <= target && (!best || t->bytes > best->bytes))
            best = *t;
        if (inWindow(*t))
            break;
        double next;
        if (s.out.trials.size() == 1) {
            next = q + (aim / double(t->bytes) - 1.0) * meanRate; // bytes ~ proportional to rate
        } else {
            auto [a, b] = nearestTwo(s.out.trials, std::log(aim),
                                     [](const RateTrial& x) { return std::log(double(x.bytes)); });
            const double la = std::log(double(a.bytes)), lb = std::log(double(b.bytes));
            next = std::abs(la - lb) < 1e-12 ? a.q + 0.5
                                             : a.q + (std::log(aim) - la) * (b.q - a.q) / (lb - la);
        }
        next = std::clamp(next, s.qMin(), s.qMax());
        if (std::any_of(s.out.trials.begin(), s.out.trials.end(),
                        [&](const RateTrial& x) { return std::abs(x.q - next) < 1e-4; }))
            break;
        q = next;
    }
    if (!best) {
        s.out.note = "even the lowest rates give a larger bundle than the target";
        best = *std::min_element(
            s.out.trials.begin(), s.out.trials.end(),
            [](const RateTrial& a, const RateTrial& b) { return a.bytes < b.bytes; });
    } else if (!inWindow(*best)) {
        s.out.note = "no trial landed within 3% under the target";
    }
    s.out.reached = inWindow(*best);
    // The final encode, evaluated (same settings, so the same bytes).
    EncodeResult r;
    auto t = s.run(best->q, true, &r);
    if (!t)
        return t.status();
    s.out.settings = s.settingsFor(best->q, true);
    s.out.result = std::move(r);
    return std::move(s.out);
}

} // namespace

Result<RateControlResult> encodeToTarget(EncoderSession& session, const EncodeSettings& base,
                                         const RateTarget& target, const ProgressFn& progress) {
    RELUME_TRY(validateSettings(base));
    if (!std::isfinite(target.value) || target.value <= 0)
        return Status::error(ErrorCode::InvalidArgument, "the rate-control target must be > 0");
    Search s{session, base, progress, {}, {}};
    if (base.profile == Profile::Rd && base.block == 0) {
        auto choice = chooseBlockSize(session.data(), base, [&](std::string_view stage, double) {
            return !progress || progress(stage, 0.0);
        });
        if (!choice)
            return choice.status();
        s.block = *choice;
        s.base.block = choice->block;
    }
    if (base.profile == Profile::Paper) {
        const std::pair<const char*, double> rates[] = {{"R_B", base.rates.eigen},
                                                        {"R_A", base.rates.coeff},
                                                        {"the mean rate", base.rates.mean}};
        for (const auto& [name, rate] : rates) {
            if (rate >= kMinRate && rate <= kMaxRate)
                continue;
            char buf[200];
            std::snprintf(buf, sizeof buf,
                          "%s %.2f bits is outside the range rate control moves the rates in "
                          "(%.2f to %.0f bits): the search clamps it, starting from %.2f",
                          name, rate, kMinRate, kMaxRate, std::clamp(rate, kMinRate, kMaxRate));
            s.out.warnings.push_back(buf);
        }
    }
    return target.kind == RateTarget::Kind::Psnr ? searchPsnr(s, target.value)
                                                 : searchSize(s, target.value);
}

} // namespace relume
