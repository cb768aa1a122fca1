// Hardening of the readers: real bundles mutated every way a damaged or hostile file can be
// (truncation at every chunk boundary, bit flips in each chunk with the checksums fixed up so the
// inner decoders see them, a wrong version, absurd sizes), and the regression inputs under
// tests/data/regress/. Each must be rejected with a message, or decode to a finite model; never a
// crash, a hang or a huge allocation. Every case runs in a forked child with an address-space
// limit and an alarm, and reports its peak resident memory.
#include "codec/coefficient_codec.h"
#include "codec/plane_codec.h"
#include "relume/bundle.h"
#include "relume/bundle_format.h"
#include "relume/encoder.h"
#include "relume/light_file.h"
#include "util/byte_io.h"

#include "../fuzz/fuzz_util.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

using namespace relume;
namespace fs = std::filesystem;

namespace {

constexpr int kCaseSeconds = 20;          // a case running longer is a hang
constexpr long kAddressSpaceMiB = 2048;   // beyond what the process had at the fork
constexpr long kSmallPeakKiB = 64 * 1024; // "rejected before allocating"

// ---- the forked runner ----

struct Outcome {
    bool ok = false;     // decoded (or parsed)
    bool finite = true;  // a decoded model holds only finite values
    int code = 0;        // ErrorCode when !ok
    std::string message; // Status message when !ok
    long peakKiB = 0;    // growth of the peak resident set during the case
    long allowedKiB = 0; // what the case may legitimately use (set by the case)
    std::string death;   // non-empty: the child died in this case (crash, hang, ...)
};

long statusKiB(const char* field) {
    std::ifstream f("/proc/self/status");
    std::string line;
    const size_t n = std::strlen(field);
    while (std::getline(f, line))
        if (line.compare(0, n, field) == 0)
            return std::atol(line.c_str() + n + 1);
    return 0;
}

// Resets VmHWM to the current resident set (Linux >= 4.0); false where /proc forbids it.
bool resetPeak() {
    FILE* f = std::fopen("/proc/self/clear_refs", "w");
    if (!f)
        return false;
    const bool ok = std::fputs("5", f) >= 0;
    return std::fclose(f) == 0 && ok;
}

std::string oneLine(std::string s) {
    std::replace(s.begin(), s.end(), '\n', ' ');
    return s;
}

std::string describeDeath(int status) {
    if (WIFSIGNALED(status)) {
        const int sig = WTERMSIG(status);
        if (sig == SIGALRM)
            return "hang (more than " + std::to_string(kCaseSeconds) + " s)";
        return std::string("killed by signal ") + strsignal(sig) +
               (sig == SIGABRT ? " (uncaught exception, failed allocation or sanitizer report)"
                               : "");
    }
    return "exited with status " + std::to_string(WEXITSTATUS(status));
}

// Runs fn on every case, each in a forked child (several cases per child; after a death the
// next child resumes with the following case).
std::vector<Outcome> runIsolated(size_t count, const std::function<Outcome(size_t)>& fn) {
    std::vector<Outcome> out(count);
    size_t next = 0;
    while (next < count) {
        int fds[2];
        if (::pipe(fds) != 0) {
            ADD_FAILURE() << "pipe failed";
            return out;
        }
        std::fflush(nullptr);
        const pid_t pid = ::fork();
        if (pid < 0) {
            ADD_FAILURE() << "fork failed";
            return out;
        }
        if (pid == 0) {
            ::close(fds[0]);
            FILE* report = ::fdopen(fds[1], "w");
            rlimit limit{};
            const rlim_t vm = rlim_t(statusKiB("VmSize:")) * 1024;
            limit.rlim_cur = limit.rlim_max = vm + (rlim_t(kAddressSpaceMiB) << 20);
            ::setrlimit(RLIMIT_AS, &limit);
            for (size_t i = next; i < count; ++i) {
                std::fprintf(report, "B %zu\n", i);
                std::fflush(report);
                const bool reset = resetPeak();
                const long before = statusKiB(reset ? "VmRSS:" : "VmHWM:");
                ::alarm(kCaseSeconds);
                Outcome o;
                try {
                    o = fn(i);
                } catch (const std::exception& e) {
                    // Never let the child return into the test body (it would run the rest of
                    // the suite a second time).
                    std::fprintf(report, "X %zu %s\n", i, oneLine(e.what()).c_str());
                    std::fflush(report);
                    ::_exit(3);
                } catch (...) {
                    std::fprintf(report, "X %zu a non-standard exception\n", i);
                    std::fflush(report);
                    ::_exit(3);
                }
                ::alarm(0);
                o.peakKiB = std::max(0L, statusKiB("VmHWM:") - before);
                std::fprintf(report, "E %zu %d %d %d %ld %ld %s\n", i, int(o.ok), int(o.finite),
                             o.code, o.peakKiB, o.allowedKiB, oneLine(o.message).c_str());
                std::fflush(report);
            }
            std::fclose(report);
            ::_exit(0);
        }
        ::close(fds[1]);
        FILE* in = ::fdopen(fds[0], "r");
        size_t begun = count, last = next;
        bool ended = true;
        char* line = nullptr;
        size_t cap = 0;
        while (::getline(&line, &cap, in) > 0) {
            size_t i = 0;
            if (line[0] == 'B' && std::sscanf(line, "B %zu", &i) == 1) {
                begun = i;
                ended = false;
            } else if (line[0] == 'X' && std::sscanf(line, "X %zu", &i) == 1 && i < count) {
                std::string what = line;
                while (!what.empty() && what.back() == '\n')
                    what.pop_back();
                const size_t space = what.find(' ', 2);
                out[i].death = "exception escaped: " +
                               (space == std::string::npos ? what : what.substr(space + 1));
                last = i + 1;
                ended = true;
            } else if (line[0] == 'E') {
                int ok = 0, finite = 0, code = 0, used = 0;
                long peak = 0, allowed = 0;
                if (std::sscanf(line, "E %zu %d %d %d %ld %ld %n", &i, &ok, &finite, &code, &peak,
                                &allowed, &used) >= 6 &&
                    i < count) {
                    Outcome& o = out[i];
                    o.ok = ok;
                    o.finite = finite;
                    o.code = code;
                    o.peakKiB = peak;
                    o.allowedKiB = allowed;
                    std::string msg = line + used;
                    while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' '))
                        msg.pop_back();
                    o.message = msg;
                    last = i + 1;
                    ended = true;
                }
            }
        }
        std::free(line);
        std::fclose(in);
        int status = 0;
        ::waitpid(pid, &status, 0);
        const bool clean = WIFEXITED(status) && WEXITSTATUS(status) == 0;
        if (begun < count && !out[begun].death.empty()) {
            next = begun + 1;
        } else if (!ended && begun < count) {
            out[begun].death = describeDeath(status);
            next = begun + 1;
        } else if (!clean) {
            if (last < count)
                out[last].death = describeDeath(status) + " (between cases)";
            next = last + 1;
        } else {
            next = count;
        }
    }
    return out;
}

// ---- bundles and their layout ----

std::vector<uint8_t> encodeSmall(bool separated) {
    DataSet d = separated ? test::syntheticU8(24, 40, 9,
                                              [](int i, int x, int y, int c) {
                                                  return (x * 7 + y * 3 + i * 29 + c * 50) % 256;
                                              })
                          : test::smallSample(32, 3, 4);
    EncodeSettings s = test::paperDefaults(); // the Lloyd-Max streams these cases poke at
    s.k = separated ? 2 : 4;
    s.block = separated ? 8 : 16;
    s.color = separated ? ColorMode::Separated : ColorMode::Mixed;
    s.evaluate = false;
    s.threads = 1;
    auto r = encodeDataSet(d, s);
    EXPECT_TRUE(r.isOk()) << r.status().message();
    return r ? r->bundle : std::vector<uint8_t>{};
}

const std::vector<uint8_t>& mixedBundle() {
    static const std::vector<uint8_t> b = encodeSmall(false);
    return b;
}
const std::vector<uint8_t>& separatedBundle() {
    static const std::vector<uint8_t> b = encodeSmall(true);
    return b;
}

struct ChunkAt {
    uint32_t tag = 0;
    size_t header = 0;  // offset of the tag
    size_t payload = 0; // offset of the payload
    size_t size = 0;
};

std::vector<ChunkAt> chunkLayout(const std::vector<uint8_t>& b) {
    std::vector<ChunkAt> out;
    size_t pos = bundle::kHeaderSize;
    while (pos + 12 <= b.size()) {
        ChunkAt c;
        std::memcpy(&c.tag, b.data() + pos, 4);
        uint64_t n = 0;
        std::memcpy(&n, b.data() + pos + 4, 8);
        c.header = pos;
        c.payload = pos + 12;
        c.size = size_t(n);
        out.push_back(c);
        pos = c.payload + c.size + 4;
    }
    return out;
}

std::string tagText(uint32_t tag) {
    std::string s(4, '?');
    std::memcpy(s.data(), &tag, 4);
    return s;
}

template <class T> void put(std::vector<uint8_t>& b, size_t at, T v) {
    std::memcpy(b.data() + at, &v, sizeof v);
}

using test::withPayload;

std::vector<uint8_t> payloadOf(const std::vector<uint8_t>& good, uint32_t tag) {
    auto chunks = readChunks(good.data(), good.size());
    for (const Chunk& c : *chunks)
        if (c.tag == tag)
            return c.payload;
    return {};
}

// What a decode of this bundle may legitimately hold, from its META (0 if it has none).
long declaredKiB(const std::vector<uint8_t>& b) {
    auto info = readBundleInfo(b);
    if (!info)
        return 0;
    const Model& h = info->header;
    const double planes = double(h.planeSize()) * 3.0 * (1 + h.components());
    const double coeffs = double(h.count) * h.components() * h.layout.count();
    return long((2 * planes + coeffs) * 4.0 / 1024.0);
}

Outcome decodeCase(const std::vector<uint8_t>& bytes, int threads = 1) {
    Outcome o;
    o.allowedKiB = std::max(kSmallPeakKiB, 3 * declaredKiB(bytes));
    auto m = decodeBundle(bytes, threads);
    o.ok = m.isOk();
    if (!o.ok) {
        o.code = int(m.status().code());
        o.message = m.status().message();
        return o;
    }
    o.finite =
        fuzz::allFinite(m->coeff) && fuzz::allFinite(m->meanRgb) && fuzz::allFinite(m->eigenRgb);
    return o;
}

// Every outcome: alive, within its memory, finite when decoded; rejected ones with a message.
// Returns how many cases decoded.
int checkOutcomes(const std::vector<Outcome>& out, const std::function<std::string(size_t)>& name,
                  const std::function<bool(size_t)>& mustFail) {
    int decoded = 0, failed = 0;
    for (size_t i = 0; i < out.size(); ++i) {
        const Outcome& o = out[i];
        std::string problem;
        if (!o.death.empty())
            problem = o.death;
        else if (o.peakKiB > o.allowedKiB)
            problem = "peak memory grew by " + std::to_string(o.peakKiB / 1024) + " MiB (allowed " +
                      std::to_string(o.allowedKiB / 1024) + " MiB)";
        else if (o.ok && mustFail(i))
            problem = "accepted";
        else if (o.ok && !o.finite)
            problem = "decoded to non-finite values";
        else if (!o.ok && o.message.empty())
            problem = "rejected without a message";
        decoded += o.death.empty() && o.ok;
        if (!problem.empty() && ++failed <= 20) // the first few are enough to see the pattern
            ADD_FAILURE() << name(i) << ": " << problem
                          << (o.message.empty() ? "" : " [" + o.message + "]");
    }
    if (failed > 20)
        ADD_FAILURE() << failed << " cases failed in all";
    return decoded;
}
auto always = [](size_t) { return true; };
auto never = [](size_t) { return false; };

// Every byte offset where a chunk's framing or payload starts or ends, +-1.
std::vector<size_t> boundaries(const std::vector<uint8_t>& b) {
    std::vector<size_t> at = {0, 1, 8, 12, 16, bundle::kHeaderSize - 1};
    for (const ChunkAt& c : chunkLayout(b))
        for (size_t p : {c.header, c.header + 4, c.payload, c.payload + c.size / 2,
                         c.payload + c.size, c.payload + c.size + 4})
            for (long d : {-1L, 0L, 1L})
                if (long(p) + d >= 0)
                    at.push_back(size_t(long(p) + d));
    std::sort(at.begin(), at.end());
    at.erase(std::unique(at.begin(), at.end()), at.end());
    at.erase(std::remove_if(at.begin(), at.end(), [&](size_t p) { return p >= b.size(); }),
             at.end());
    return at;
}

// Offsets of the u32 size of every part of a MEAN or EIGN payload.
std::vector<size_t> partSizeOffsets(const std::vector<uint8_t>& payload) {
    std::vector<size_t> at;
    ByteReader r(payload);
    const uint32_t n = r.u32();
    for (uint32_t i = 0; i < n && !r.failed(); ++i) {
        at.push_back(r.position());
        r.blob();
    }
    return at;
}

} // namespace

TEST(Hardening, TruncationAtEveryChunkBoundaryIsRejected) {
    for (const auto* good : {&mixedBundle(), &separatedBundle()}) {
        const auto cuts = boundaries(*good);
        ASSERT_GT(cuts.size(), 20u);
        auto out = runIsolated(cuts.size(), [&](size_t i) {
            return decodeCase(std::vector<uint8_t>(good->begin(), good->begin() + long(cuts[i])));
        });
        checkOutcomes(
            out, [&](size_t i) { return "cut at " + std::to_string(cuts[i]); }, always);
        for (size_t i = 0; i < out.size(); ++i)
            if (out[i].death.empty()) {
                EXPECT_EQ(out[i].code, int(ErrorCode::FormatError)) << out[i].message;
                const std::string& m = out[i].message;
                EXPECT_TRUE(m.find("truncated") != std::string::npos ||
                            m.find("too short") != std::string::npos)
                    << "cut at " << cuts[i] << ": " << m;
            }
    }
}

// A shorter payload with a correct checksum: only the chunk's own reader can tell.
TEST(Hardening, TruncatedPayloadsBehindValidChecksumsAreRejected) {
    const auto& good = mixedBundle();
    std::vector<std::pair<uint32_t, size_t>> cases; // tag, new length
    for (const ChunkAt& c : chunkLayout(good)) {
        std::vector<size_t> lengths;
        const size_t step = std::max<size_t>(1, c.size / 64);
        for (size_t n = 0; n < c.size; n += step)
            lengths.push_back(n);
        for (long d : {-5L, -4L, -3L, -2L, -1L})
            if (long(c.size) + d >= 0)
                lengths.push_back(size_t(long(c.size) + d));
        if (c.tag == bundle::kTagMean || c.tag == bundle::kTagEigen)
            for (size_t p : partSizeOffsets(payloadOf(good, c.tag)))
                lengths.insert(lengths.end(), {p, p + 4, p + 5});
        for (size_t n : lengths)
            if (n < c.size)
                cases.emplace_back(c.tag, n);
    }
    auto out = runIsolated(cases.size(), [&](size_t i) {
        return decodeCase(withPayload(good, cases[i].first,
                                      [&](std::vector<uint8_t>& p) { p.resize(cases[i].second); }));
    });
    const int decoded = checkOutcomes(
        out,
        [&](size_t i) {
            return tagText(cases[i].first) + " cut to " + std::to_string(cases[i].second) +
                   " bytes";
        },
        always);
    EXPECT_EQ(decoded, 0);
}

TEST(Hardening, BitFlipsBehindFixedChecksumsNeverCrash) {
    struct Flip {
        int bundle;
        uint32_t tag;
        size_t byte;
        int bit;
    };
    std::vector<Flip> flips;
    std::mt19937 rng(20261213);
    const std::vector<uint8_t>* bundles[2] = {&mixedBundle(), &separatedBundle()};
    for (int b = 0; b < 2; ++b)
        for (const ChunkAt& c : chunkLayout(*bundles[b])) {
            // Every byte of RANK and of META's fixed fields and first sample (bits 0 and 7 and
            // one more); a spread of the other sample records and of the coded payloads.
            const size_t every = c.tag == bundle::kTagRank   ? c.size
                                 : c.tag == bundle::kTagMeta ? std::min<size_t>(c.size, 100)
                                                             : 0;
            const size_t picks = every + std::min<size_t>(c.size - every, 150);
            for (size_t k = 0; k < picks; ++k) {
                const size_t byte = k < every ? k : every + size_t(rng() % (c.size - every));
                if (k < every) {
                    flips.push_back({b, c.tag, byte, 0});
                    flips.push_back({b, c.tag, byte, 7});
                }
                flips.push_back({b, c.tag, byte, int(1 + rng() % 6)});
            }
        }
    auto out = runIsolated(flips.size(), [&](size_t i) {
        const Flip& f = flips[i];
        return decodeCase(
            withPayload(*bundles[f.bundle], f.tag,
                        [&](std::vector<uint8_t>& p) { p[f.byte] ^= uint8_t(1 << f.bit); }),
            i % 2 ? 2 : 1);
    });
    const int decoded = checkOutcomes(
        out,
        [&](size_t i) {
            return (flips[i].bundle ? "separated " : "mixed ") + tagText(flips[i].tag) + " byte " +
                   std::to_string(flips[i].byte) + " bit " + std::to_string(flips[i].bit) +
                   " (checksum fixed)";
        },
        never);
    // Most flips must be caught by some check; many in coded streams still decode (to other
    // values), which is expected of an entropy coder without per-stream checksums.
    std::printf("[ hardening ] %zu bit flips behind fixed checksums: %d decoded, %zu rejected\n",
                flips.size(), decoded, flips.size() - size_t(decoded));
    EXPECT_LT(decoded, int(flips.size()));

    // Without the fix-up, every flip is a checksum mismatch naming the chunk.
    for (const ChunkAt& c : chunkLayout(mixedBundle())) {
        if (c.size == 0)
            continue;
        auto bad = mixedBundle();
        bad[c.payload + c.size / 3] ^= 0x20;
        auto r = decodeBundle(bad);
        ASSERT_FALSE(r.isOk());
        EXPECT_NE(r.status().message().find("checksum mismatch in chunk " + tagText(c.tag)),
                  std::string::npos)
            << r.status().message();
    }
}

TEST(Hardening, WrongVersionIsRejectedByName) {
    for (uint32_t v : {0u, 2u, 7u, 0xFFFFFFFFu}) {
        auto bad = mixedBundle();
        put<uint32_t>(bad, 8, v);
        auto r = decodeBundle(bad);
        ASSERT_FALSE(r.isOk());
        EXPECT_NE(r.status().message().find("checksum"), std::string::npos) << r.status().message();
        fuzz::fixChecksums(bad);
        r = decodeBundle(bad);
        ASSERT_FALSE(r.isOk());
        EXPECT_EQ(r.status().code(), ErrorCode::FormatError);
        EXPECT_NE(r.status().message().find("unsupported bundle version " + std::to_string(v)),
                  std::string::npos)
            << r.status().message();
    }
    // The META chunk's own revision.
    auto bad = withPayload(mixedBundle(), bundle::kTagMeta,
                           [](std::vector<uint8_t>& p) { put<uint32_t>(p, 0, 4); });
    auto r = decodeBundle(bad);
    ASSERT_FALSE(r.isOk());
    EXPECT_NE(r.status().message().find("revision 4"), std::string::npos) << r.status().message();
}

// Sizes that would allocate gigabytes if believed: each rejected before it allocates.
TEST(Hardening, AbsurdSizesAreRejectedBeforeAllocating) {
    const auto& good = mixedBundle();
    const auto layout = chunkLayout(good);
    struct Case {
        std::string name;
        std::vector<uint8_t> bytes;
        std::string expect; // substring of the message
        bool mustFail = true;
    };
    std::vector<Case> cases;
    auto framing = [&](const std::string& name, const std::function<void(std::vector<uint8_t>&)>& f,
                       const std::string& expect) {
        auto b = good;
        f(b);
        fuzz::fixChecksums(b);
        cases.push_back({name, b, expect});
    };
    auto inChunk = [&](const std::string& name, uint32_t tag,
                       const std::function<void(std::vector<uint8_t>&)>& f,
                       const std::string& expect) {
        cases.push_back({name, withPayload(good, tag, f), expect});
    };
    // A huge image: without the (optional) RANK chunk, whose size would give it away.
    // A huge image, without the (optional) RANK chunk whose size would give it away, or with
    // one of the right size that keeps 1 component per block.
    auto hugeImage = [&](const std::string& name, uint32_t w, uint32_t h, uint32_t count,
                         bool withRank = false) {
        auto chunks = readChunks(good.data(), good.size());
        ASSERT_TRUE(chunks.isOk());
        std::vector<Chunk> kept;
        for (Chunk& c : *chunks) {
            if (c.tag == bundle::kTagRank)
                continue;
            if (c.tag == bundle::kTagMeta) {
                put<uint32_t>(c.payload, 4, w);
                put<uint32_t>(c.payload, 8, h);
                if (count)
                    put<uint32_t>(c.payload, 16, count);
            }
            kept.push_back(c);
        }
        if (withRank) {
            auto info = readBundleInfo(writeChunks(kept));
            ASSERT_TRUE(info.isOk()) << info.status().message();
            const size_t units = size_t(info->header.groups()) * info->header.layout.count();
            kept.insert(kept.begin() + 1, Chunk{bundle::kTagRank, std::vector<uint8_t>(units, 1)});
        }
        cases.push_back({name, writeChunks(kept), ""});
    };
    // Framing.
    for (uint64_t n : {uint64_t(1) << 40, ~uint64_t(0), uint64_t(good.size())})
        framing(
            "META payload size " + std::to_string(n),
            [&](auto& b) { put<uint64_t>(b, layout[0].header + 4, n); }, "truncated");
    framing(
        "last chunk size + 1",
        [&](auto& b) {
            put<uint64_t>(b, layout.back().header + 4, uint64_t(layout.back().size) + 1);
        },
        "truncated");
    for (uint32_t n : {0u, 65u, 0xFFFFFFFFu})
        framing(
            "chunk count " + std::to_string(n), [&](auto& b) { put<uint32_t>(b, 12, n); },
            "chunks");
    framing(
        "one chunk more than present",
        [&](auto& b) { put<uint32_t>(b, 12, uint32_t(layout.size() + 1)); }, "truncated");
    // META: revision u32 | width | height | block | count | k | ...
    auto meta = [&](const std::string& name, size_t at, uint32_t v, const std::string& expect) {
        inChunk(
            name, bundle::kTagMeta, [=](auto& p) { put<uint32_t>(p, at, v); }, expect);
    };
    meta("width 65537", 4, 65537, "out of range");
    meta("width 2^31", 4, 0x80000000u, "out of range");
    meta("height 0xFFFFFFFF", 8, 0xFFFFFFFFu, "out of range");
    meta("block 4096", 12, 4096, "block size");
    meta("sample count 2^20", 16, 1u << 20, "truncated");
    meta("sample count 2^32-1", 16, 0xFFFFFFFFu, "out of range");
    meta("k 2^31", 20, 0x80000000u, "out of range");
    meta("k 255", 20, 255, "");
    // Image sizes META accepts but whose planes (16 GiB and more) no decode should attempt.
    hugeImage("image 65536 x 4096 (2^28 pixels)", 65536, 4096, 0);
    hugeImage("image 16384 x 16384", 16384, 16384, 0);
    hugeImage("image 4096 x 65536", 4096, 65536, 0);
    hugeImage("image 16384 x 16384, 2^20 samples declared", 16384, 16384, 1u << 20);
    hugeImage("image 65536 x 4096 with a RANK chunk of 2^20 blocks", 65536, 4096, 0, true);
    // The first sample name's length (after the fixed fields): find it as the u32 before "img_".
    {
        const auto p = payloadOf(good, bundle::kTagMeta);
        const std::string text(p.begin(), p.end());
        const size_t name = text.find("img_");
        ASSERT_NE(name, std::string::npos);
        for (uint32_t n : {1025u, 0x7FFFFFFFu, 0xFFFFFFFFu})
            inChunk(
                "sample name length " + std::to_string(n), bundle::kTagMeta,
                [=](auto& q) { put<uint32_t>(q, name - 4, n); }, "");
    }
    // Part lists.
    for (uint32_t tag : {bundle::kTagMean, bundle::kTagEigen}) {
        const std::string t = tagText(tag);
        for (uint32_t n : {0u, 0x7FFFFFFFu, 0xFFFFFFFFu})
            inChunk(
                t + " part count " + std::to_string(n), tag,
                [=](auto& p) { put<uint32_t>(p, 0, n); }, "parts");
        const auto parts = partSizeOffsets(payloadOf(good, tag));
        for (size_t k : {size_t(0), parts.size() - 1})
            for (uint32_t n : {0x7FFFFFFFu, 0xFFFFFFFFu})
                inChunk(
                    t + " part " + std::to_string(k) + " size " + std::to_string(n), tag,
                    [=](auto& p) { put<uint32_t>(p, parts[k], n); }, "");
        // Inside the first plane: the coded stream length after the 64 source headers.
        inChunk(
            t + " plane 0 stream length 2^32-1", tag,
            [&](auto& p) {
                ByteReader r(p.data() + parts[0] + 4, p.size() - parts[0] - 4);
                for (int mu = 0; mu < 64; ++mu) {
                    const uint16_t levels = r.u16();
                    if (levels >= 1)
                        r.f32();
                    if (levels >= 2)
                        r.u8();
                }
                put<uint32_t>(p, parts[0] + 4 + r.position(), 0xFFFFFFFFu);
            },
            "");
        inChunk(
            t + " plane 0 DC levels 65535", tag,
            [&](auto& p) { put<uint16_t>(p, parts[0] + 4, 0xFFFF); }, "");
        // Values a decoder could overflow on: a huge DC constant or lowest level, a huge gap
        // exponent. Rejected, or decoded to finite values.
        const auto payload = payloadOf(good, tag);
        uint16_t dcLevels = 0;
        std::memcpy(&dcLevels, payload.data() + parts[0] + 4, 2);
        if (dcLevels >= 1) {
            for (float v : {3e38f, -3e38f, 1e30f}) {
                inChunk(
                    t + " plane 0 DC lowest level " + std::to_string(v), tag,
                    [&](auto& p) { put<float>(p, parts[0] + 4 + 2, v); }, "");
                cases.back().mustFail = false;
            }
        }
        if (dcLevels >= 2) {
            for (int8_t e : {int8_t(127), int8_t(100), int8_t(-128)}) {
                inChunk(
                    t + " plane 0 DC gap exponent " + std::to_string(e), tag,
                    [&](auto& p) { p[parts[0] + 4 + 2 + 4] = uint8_t(e); }, "");
                cases.back().mustFail = false;
            }
        }
    }
    // COEF: one coded table (CODED_STREAMS.md 3: u32 rowLength, then per source u16 M
    // [f64 step, u8 predictor], then the streams), or a part list of one table per component.
    {
        const auto p = payloadOf(good, bundle::kTagCoeff);
        auto info = readBundleInfo(good);
        ASSERT_TRUE(info.isOk());
        const int nc = info->header.components();
        size_t base = 0;
        int sources = nc;
        const auto parts = partSizeOffsets(p);
        if (parts.size() == size_t(nc) && p.size() >= 4) {
            ByteReader r(p);
            r.u32();
            for (int c = 0; c < nc; ++c)
                r.blob();
            if (!r.failed() && r.remaining() == 0) {
                base = parts[0] + 4;
                sources = 1;
            }
        }
        ByteReader r(p.data() + base, p.size() - base);
        r.u32();
        const uint16_t m0 = r.u16();
        ASSERT_GT(m0, 0) << "the first coefficient source of the test bundle is not coded";
        inChunk(
            "COEF source 0 index range 65535", bundle::kTagCoeff,
            [=](auto& q) { put<uint16_t>(q, base + 4, 0xFFFF); }, "");
        inChunk(
            "COEF source 0 step inf", bundle::kTagCoeff,
            [=](auto& q) { put<double>(q, base + 6, HUGE_VAL); }, "");
        inChunk(
            "COEF source 0 step NaN", bundle::kTagCoeff,
            [=](auto& q) { put<double>(q, base + 6, std::nan("")); }, "");
        inChunk(
            "COEF source 0 step 1e300", bundle::kTagCoeff,
            [=](auto& q) { put<double>(q, base + 6, 1e300); }, "");
        cases.back().mustFail = false; // finite as a double; must still decode to finite floats
        inChunk(
            "COEF source 0 predictor 200", bundle::kTagCoeff, [=](auto& q) { q[base + 14] = 200; },
            "");
        inChunk(
            "COEF row length 2^32-1", bundle::kTagCoeff,
            [=](auto& q) { put<uint32_t>(q, base, 0xFFFFFFFFu); }, "");
        cases.back().mustFail = false; // only read by the grid predictor
        // The first source stream length: after every source header of the table.
        r.skip(8 + 1);
        for (int j = 1; j < sources; ++j)
            if (r.u16() > 0)
                r.skip(8 + 1);
        const size_t at = base + r.position();
        for (uint32_t n : {0x7FFFFFFFu, 0xFFFFFFFFu})
            inChunk(
                "COEF first stream length " + std::to_string(n), bundle::kTagCoeff,
                [=](auto& q) { put<uint32_t>(q, at, n); }, "");
    }

    auto out = runIsolated(cases.size(), [&](size_t i) {
        Outcome o = decodeCase(cases[i].bytes);
        o.allowedKiB = kSmallPeakKiB; // whatever the file declares
        return o;
    });
    checkOutcomes(
        out, [&](size_t i) { return cases[i].name; }, [&](size_t i) { return cases[i].mustFail; });
    for (size_t i = 0; i < out.size(); ++i) {
        if (out[i].death.empty() && !cases[i].expect.empty()) {
            EXPECT_NE(out[i].message.find(cases[i].expect), std::string::npos)
                << cases[i].name << ": " << out[i].message;
        }
    }
}

TEST(Hardening, LoadBundleNamesTheFile) {
    const fs::path dir =
        fs::temp_directory_path() / ("relume-hardening-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const fs::path file = dir / "cut.relume";
    const auto& good = mixedBundle();
    {
        std::ofstream f(file, std::ios::binary);
        f.write(reinterpret_cast<const char*>(good.data()), long(good.size() / 2));
    }
    auto r = loadBundle(file.string());
    ASSERT_FALSE(r.isOk());
    EXPECT_NE(r.status().message().find(file.string()), std::string::npos) << r.status().message();
    EXPECT_NE(r.status().message().find("truncated"), std::string::npos) << r.status().message();
    fs::remove_all(dir);
}

// Encoding is deterministic: the same input twice, and with another thread count, gives the
// same bytes.
TEST(Hardening, EncodingTwiceGivesIdenticalBundles) {
    DataSet d = test::smallSample(40, 4, 5);
    EncodeSettings s;
    s.k = 5;
    s.evaluate = false;
    s.threads = 1;
    auto a = encodeDataSet(d, s);
    ASSERT_TRUE(a.isOk()) << a.status().message();
    auto b = encodeDataSet(d, s);
    ASSERT_TRUE(b.isOk());
    EXPECT_TRUE(a->bundle == b->bundle);
    s.threads = 2;
    auto c = encodeDataSet(d, s);
    ASSERT_TRUE(c.isOk());
    EXPECT_TRUE(a->bundle == c->bundle) << "the bundle depends on the thread count";
}

// Every file under tests/data/regress/ (inputs that once crashed a reader, or were made to stress
// one): by extension, a bundle, an .lp file, a coded plane or a coefficient table (the formats
// of the fuzz targets, see tests/fuzz/). Each is read without a crash, a hang or a huge
// allocation; a file named reject-* must be rejected.
TEST(Hardening, RegressionInputs) {
    const fs::path dir = fs::path(RELUME_TEST_DATA_DIR) / "regress";
    std::vector<fs::path> files;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.is_regular_file() && e.path().filename() != "README.md")
            files.push_back(e.path());
    std::sort(files.begin(), files.end());
    ASSERT_FALSE(files.empty()) << "no regression inputs in " << dir;
    auto out = runIsolated(files.size(), [&](size_t i) {
        Outcome o;
        o.allowedKiB = kSmallPeakKiB * 4;
        const fs::path& f = files[i];
        const std::string ext = f.extension().string();
        if (ext == ".lp") {
            auto r = parseLightFile(f.string());
            o.ok = r.isOk();
            if (!o.ok)
                o.message = r.status().message();
            return o;
        }
        std::ifstream in(f, std::ios::binary);
        std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                   std::istreambuf_iterator<char>());
        auto u16 = [&](size_t at) { return int(bytes[at] | bytes[at + 1] << 8); };
        if (ext == ".plane" && bytes.size() >= 4) {
            const int w = u16(0), h = u16(2);
            const bool valid = w > 0 && h > 0 && w % 8 == 0 && h % 8 == 0;
            if (valid && size_t(w) * h > (size_t(1) << 22)) {
                o.message = "plane too large for this test";
                return o;
            }
            std::vector<float> plane(valid ? size_t(w) * h : 1);
            ByteReader r(bytes.data() + 4, bytes.size() - 4);
            Status s = decodePlane(r, w, h, plane.data());
            o.ok = s.isOk();
            o.message = s.message();
            o.finite = !o.ok || fuzz::allFinite(plane);
            return o;
        }
        if (ext == ".coef" && bytes.size() >= 6) {
            std::vector<float> coeff;
            ByteReader r(bytes.data() + 6, bytes.size() - 6);
            Status s = decodeCoefficients(r, u16(0), u16(2), u16(4), 1, coeff);
            o.ok = s.isOk();
            o.message = s.message();
            o.finite = !o.ok || fuzz::allFinite(coeff);
            return o;
        }
        Outcome d = decodeCase(bytes);
        d.allowedKiB = std::max(d.allowedKiB, o.allowedKiB);
        return d;
    });
    checkOutcomes(
        out, [&](size_t i) { return files[i].filename().string(); }, never);
    for (size_t i = 0; i < files.size(); ++i) {
        if (files[i].filename().string().rfind("reject-", 0) == 0 && out[i].death.empty()) {
            EXPECT_FALSE(out[i].ok) << files[i].filename() << " was accepted";
        }
    }
}
