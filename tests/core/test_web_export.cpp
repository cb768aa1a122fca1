// Publishing for the RTI viewers (relume/web_export.h). The exported files are read back and
// evaluated with the viewers' arithmetic re-implemented here, independently of the exporter:
// OpenLIME's ShaderRTI (BLN.lightWeights + MRGB.render, HSH.lightWeights + RGB.render) and the
// PTM 1.2 LRGB layout of the HP Labs format document.
#include "relume/bundle.h"
#include "relume/color.h"
#include "relume/encoder.h"
#include "relume/image_io.h"
#include "relume/web_export.h"

#include "test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

using namespace relume;
namespace fs = std::filesystem;

namespace {

struct Fixture {
    std::string dir;
    std::string bundlePath;
    Model model;
    // The bundle's relighting at each captured light, 8-bit sRGB: [light][pixel * 3 + c].
    std::vector<std::vector<uint8_t>> ref;
    Fixture() {
        dir = (fs::temp_directory_path() / ("relume_web_" + std::to_string(::getpid()))).string();
        fs::create_directories(dir);
        // The sample scene under 40 scattered lights (as domes and hand-held rigs give them).
        const int size = 48, m = 40;
        SampleScene scene(size, size);
        DataSet data;
        data.source = "scattered sample";
        data.stack.allocate(size, size, m, SampleFormat::UInt8, Transfer::SRGB);
        std::mt19937 rng(7);
        std::uniform_real_distribution<double> u(0, 1);
        for (int i = 0; i < m; ++i) {
            const double theta = std::acos(0.2 + 0.8 * u(rng)), phi = 6.283185307 * u(rng);
            const Eigen::Vector3d d = anglesToDirection(theta, phi);
            const ImageF img = scene.render(d, 1);
            uint8_t* dst = data.stack.u8Image(i);
            for (size_t j = 0; j < img.data.size(); ++j)
                dst[j] = linearToSrgb8(img.data[j]);
            data.names.push_back("img_" + std::to_string(i) + ".png");
            data.directions.push_back(d);
        }
        data.grid = detectGrid(data.directions);
        EncodeSettings s;
        s.evaluate = false;
        auto r = encodeDataSet(data, s);
        EXPECT_TRUE(r.isOk()) << r.status().message();
        bundlePath = dir + "/scene.relume";
        std::ofstream(bundlePath, std::ios::binary)
            .write(reinterpret_cast<const char*>(r->bundle.data()),
                   std::streamsize(r->bundle.size()));
        auto loaded = loadBundle(bundlePath);
        EXPECT_TRUE(loaded.isOk()) << loaded.status().message();
        model = std::move(*loaded);
        for (int i = 0; i < model.count; ++i) {
            const ImageF img = model.reconstruct(i);
            std::vector<uint8_t> v(img.data.size());
            for (size_t j = 0; j < v.size(); ++j)
                v[j] = linearToSrgb8(img.data[j]);
            ref.push_back(std::move(v));
        }
    }
    ~Fixture() {
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
};

Fixture& fixture() {
    static Fixture f;
    return f;
}

uint8_t display8(double v) {
    return uint8_t(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
}

// OpenLIME's setLight: (x, y), z = sqrt(1 - x^2 - y^2).
std::array<double, 3> viewer(const Eigen::Vector3d& d) {
    const Eigen::Vector3d n = d.normalized();
    return {n.x(), n.y(), std::sqrt(std::max(0.0, 1 - n.x() * n.x() - n.y() * n.y()))};
}

double psnrOf(double sse, double n) {
    return 10 * std::log10(255.0 * 255.0 / (sse / n));
}

// OpenLIME ShaderRTI evaluated on the CPU for every captured light: PSNR against the reference.
double evaluateOpenLimeDir(const std::string& dir, const Fixture& f, std::string* type = nullptr) {
    std::ifstream in(dir + "/info.json");
    const nlohmann::json j = nlohmann::json::parse(in);
    const int w = j["width"], h = j["height"], np = j["nplanes"];
    EXPECT_EQ(w, f.model.layout.width);
    EXPECT_EQ(h, f.model.layout.height);
    EXPECT_EQ(np % 3, 0);
    EXPECT_EQ(j["format"], "jpg");
    const std::string t = j["type"], cs = j["colorspace"];
    if (type)
        *type = t;
    const auto& mat = j["materials"][0];
    const std::vector<double> scale = mat["scale"], bias = mat["bias"];
    // Textures: plane_J.jpg, values / 255, dequantised (c - bias) * scale.
    const int njpegs = (np + 2) / 3;
    std::vector<std::vector<double>> plane(size_t(np), std::vector<double>(size_t(w) * h));
    for (int jp = 0; jp < njpegs; ++jp) {
        auto img = readImage(dir + "/plane_" + std::to_string(jp) + ".jpg");
        EXPECT_TRUE(img.isOk()) << img.status().message();
        EXPECT_EQ(img->info.channels, 3);
        for (int k = 0; k < 3 && 3 * jp + k < np; ++k)
            for (size_t i = 0; i < size_t(w) * h; ++i)
                plane[size_t(3 * jp + k)][i] =
                    (img->u8[i * 3 + size_t(k)] / 255.0 - bias[size_t(3 * jp + k)]) *
                    scale[size_t(3 * jp + k)];
    }
    double sse = 0, n = 0;
    for (int l = 0; l < f.model.count; ++l) {
        const auto L = viewer(f.model.directions[size_t(l)]);
        // base[p] (vec3) for p = 0..np, as ShaderRTI.lightWeights builds the uniform.
        std::vector<std::array<double, 3>> base(size_t(np + 1), {0, 0, 0});
        if (t == "bilinear") {
            EXPECT_EQ(cs, "mrgb");
            const int res = j["resolution"];
            const std::vector<int> raw = j["basis"];
            const std::vector<double> range = mat["range"];
            EXPECT_EQ(raw.size(), size_t(np + 1) * res * res * 3);
            auto basis = [&](int p, int x, int y, int k) { // loadBasis
                const int q = raw[size_t((p * res * res + (x + y * res)) * 3 + k)];
                return p == 0 ? q / 255.0 : (q - 127) / range[size_t(p - 1)];
            };
            const double s = std::abs(L[0]) + std::abs(L[1]) + std::abs(L[2]);
            double x = (L[0] + L[1]) / s, y = (L[1] - L[0]) / s;
            x = (x + 1.0) / 2.0 * (res - 1.0);
            y = (y + 1.0) / 2.0 * (res - 1.0);
            const int sx = std::min(res - 2, std::max(0, int(std::floor(x))));
            const int sy = std::min(res - 2, std::max(0, int(std::floor(y))));
            const double dx = x - sx, dy = y - sy;
            for (int p = 0; p <= np; ++p)
                for (int k = 0; k < 3; ++k)
                    base[size_t(p)][size_t(k)] = (1 - dx) * (1 - dy) * basis(p, sx, sy, k) +
                                                 dx * (1 - dy) * basis(p, sx + 1, sy, k) +
                                                 (1 - dx) * dy * basis(p, sx, sy + 1, k) +
                                                 dx * dy * basis(p, sx + 1, sy + 1, k);
        } else {
            EXPECT_EQ(t, "hsh");
            EXPECT_EQ(cs, "rgb");
            const double PI = 3.1415;
            double phi = std::atan2(L[1], L[0]);
            if (phi < 0)
                phi = 2 * PI + phi;
            const double theta = std::min(std::acos(L[2]), PI / 2 - 0.15);
            const double cP = std::cos(phi), cT = std::cos(theta), cT2 = cT * cT;
            const double b[9] = {1.0 / std::sqrt(2 * PI),
                                 std::sqrt(6 / PI) * (cP * std::sqrt(cT - cT2)),
                                 std::sqrt(3 / (2 * PI)) * (-1 + 2 * cT),
                                 std::sqrt(6 / PI) * (std::sqrt(cT - cT2) * std::sin(phi)),
                                 std::sqrt(30 / PI) * (std::cos(2 * phi) * (-cT + cT2)),
                                 std::sqrt(30 / PI) * (cP * (-1 + 2 * cT) * std::sqrt(cT - cT2)),
                                 std::sqrt(5 / (2 * PI)) * (1 - 6 * cT + 6 * cT2),
                                 std::sqrt(30 / PI) *
                                     ((-1 + 2 * cT) * std::sqrt(cT - cT2) * std::sin(phi)),
                                 std::sqrt(30 / PI) * ((-cT + cT2) * std::sin(2 * phi))};
            for (int p = 0; p < 9 && p <= np; ++p)
                base[size_t(p)] = {b[p], b[p], b[p]};
        }
        for (size_t i = 0; i < size_t(w) * h; ++i) {
            double rgb[3];
            if (t == "bilinear") { // MRGB.render
                for (int k = 0; k < 3; ++k)
                    rgb[k] = base[0][size_t(k)];
                for (int jp = 0; jp < njpegs; ++jp)
                    for (int q = 0; q < 3; ++q)
                        for (int k = 0; k < 3; ++k)
                            rgb[k] += base[size_t(jp * 3 + 1 + q)][size_t(k)] *
                                      plane[size_t(jp * 3 + q)][i];
            } else { // RGB.render: JPEG j holds harmonic j of R, G, B
                for (int k = 0; k < 3; ++k) {
                    rgb[k] = 0;
                    for (int jp = 0; jp < njpegs; ++jp)
                        rgb[k] += base[size_t(jp)][size_t(k)] * plane[size_t(jp * 3 + k)][i];
                }
            }
            for (int k = 0; k < 3; ++k) {
                const double d = double(display8(rgb[k])) - f.ref[size_t(l)][i * 3 + size_t(k)];
                sse += d * d;
                n += 1;
            }
        }
    }
    return psnrOf(sse, n);
}

} // namespace

TEST(WebExport, OpenLimeBilinearReRendersWithinOneDbOfTheFittedModel) {
    auto& f = fixture();
    const std::string out = f.dir + "/openlime";
    WebExportOptions o;
    auto r = exportOpenLime(f.model, out, o);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    EXPECT_EQ(r->type, "bilinear");
    EXPECT_EQ(r->planes, 21); // 18 components + 3 refinement planes
    EXPECT_GE(r->resolution, 8);
    std::string type;
    const double psnr = evaluateOpenLimeDir(out, f, &type);
    EXPECT_EQ(type, "bilinear");
    // The format's own arithmetic on the written files: within 1 dB of the fitted model, and
    // what the exporter itself measured.
    EXPECT_GT(psnr, r->modelPsnr - 1.0) << "model " << r->modelPsnr;
    EXPECT_NEAR(psnr, r->exportPsnr, 0.05);
    EXPECT_GT(r->modelPsnr, 26.5); // measured 28.0 (a global model of a 40-light scene)
    EXPECT_GT(psnr, 26.5);         // measured 27.8
    for (int j = 0; j < 7; ++j)
        EXPECT_TRUE(fs::exists(out + "/plane_" + std::to_string(j) + ".jpg")) << j;
    EXPECT_FALSE(fs::exists(out + "/plane_7.jpg"));
    // More planes fit better.
    WebExportOptions o9 = o;
    o9.planes = 9;
    o9.refine = 0;
    auto r9 = exportOpenLime(f.model, f.dir + "/openlime9", o9);
    ASSERT_TRUE(r9.isOk()) << r9.status().message();
    EXPECT_LT(r9->modelPsnr, r->modelPsnr);
    EXPECT_NEAR(evaluateOpenLimeDir(f.dir + "/openlime9", f), r9->exportPsnr, 0.05);
}

TEST(WebExport, OpenLimeHshReRendersWithinOneDbOfItsFit) {
    auto& f = fixture();
    const std::string out = f.dir + "/hsh";
    WebExportOptions o;
    o.model = WebModel::Hsh;
    auto r = exportOpenLime(f.model, out, o);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    EXPECT_EQ(r->planes, 27);
    std::string type;
    const double psnr = evaluateOpenLimeDir(out, f, &type);
    EXPECT_EQ(type, "hsh");
    EXPECT_GT(psnr, r->modelPsnr - 1.0) << "model " << r->modelPsnr;
    EXPECT_NEAR(psnr, r->exportPsnr, 0.05);
    EXPECT_GT(psnr, 22.5); // measured 23.9
}

TEST(WebExport, DeepZoomPyramidOfEachPlane) {
    auto& f = fixture();
    const std::string out = f.dir + "/dz";
    WebExportOptions o;
    o.planes = 3;
    o.deepZoom = true;
    o.tileSize = 16;
    o.overlap = 1;
    auto r = exportOpenLime(f.model, out, o);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    std::ifstream in(out + "/plane_0.dzi");
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string dzi = ss.str();
    EXPECT_NE(dzi.find("xmlns=\"http://schemas.microsoft.com/deepzoom/2008\""), std::string::npos);
    EXPECT_NE(dzi.find("TileSize=\"16\""), std::string::npos);
    EXPECT_NE(dzi.find("Overlap=\"1\""), std::string::npos);
    EXPECT_NE(dzi.find("Width=\"48\""), std::string::npos);
    EXPECT_NE(dzi.find("Height=\"48\""), std::string::npos);
    // 48 -> 24 -> 12: three levels, OpenLIME's ceil(log2(48 / 16)) + 1; level 0 is one tile.
    const std::string files = out + "/plane_0_files/";
    EXPECT_TRUE(fs::exists(files + "0/0_0.jpg"));
    EXPECT_FALSE(fs::exists(files + "0/1_0.jpg"));
    EXPECT_TRUE(fs::exists(files + "1/1_1.jpg"));
    EXPECT_FALSE(fs::exists(files + "1/2_0.jpg"));
    EXPECT_TRUE(fs::exists(files + "2/2_2.jpg"));
    EXPECT_FALSE(fs::exists(files + "3"));
    // Tile sizes: inner tiles carry the overlap on each inner side.
    auto size = [&](const std::string& p) {
        auto i = readImageInfo(p);
        EXPECT_TRUE(i.isOk()) << p;
        return i.isOk() ? std::make_pair(i->width, i->height) : std::make_pair(0, 0);
    };
    EXPECT_EQ(size(files + "2/0_0.jpg"), std::make_pair(17, 17));
    EXPECT_EQ(size(files + "2/1_1.jpg"), std::make_pair(18, 18));
    EXPECT_EQ(size(files + "2/2_0.jpg"), std::make_pair(17, 17));
    EXPECT_EQ(size(files + "0/0_0.jpg"), std::make_pair(12, 12));
    // The full-resolution tiles hold the plane: tile 1_1 from (15, 15).
    auto tile = readImage(files + "2/1_1.jpg");
    auto full = readImage(out + "/plane_0.jpg");
    ASSERT_TRUE(tile.isOk() && full.isOk());
    // (Both are JPEGs of the same plane, so they differ by their coding noise; one pixel off
    // they differ by far more.)
    auto rms = [&](int ox, int oy) {
        double e = 0;
        for (int y = 0; y < 18; ++y)
            for (int x = 0; x < 18; ++x)
                for (int c = 0; c < 3; ++c) {
                    const double d = double(tile->u8[(size_t(y) * 18 + x) * 3 + c]) -
                                     full->u8[(size_t(y + oy) * 48 + x + ox) * 3 + c];
                    e += d * d;
                }
        return std::sqrt(e / (18 * 18 * 3));
    };
    EXPECT_LT(rms(15, 15), 8.0);
    EXPECT_LT(rms(15, 15) * 1.5, rms(16, 15));
    EXPECT_LT(rms(15, 15) * 1.5, rms(15, 16));
}

TEST(WebExport, PtmLrgbReadsBackAndEvaluates) {
    auto& f = fixture();
    const std::string path = f.dir + "/scene.ptm";
    auto r = exportPtm(f.model, path);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    // The test's own reader of the HP Labs layout.
    std::ifstream in(path, std::ios::binary);
    std::string version, format, ws, hs, scaleLine, biasLine;
    std::getline(in, version);
    std::getline(in, format);
    std::getline(in, ws);
    std::getline(in, hs);
    std::getline(in, scaleLine);
    std::getline(in, biasLine);
    EXPECT_EQ(version, "PTM_1.2");
    EXPECT_EQ(format, "PTM_FORMAT_LRGB");
    const int w = std::stoi(ws), h = std::stoi(hs);
    ASSERT_EQ(w, 48);
    ASSERT_EQ(h, 48);
    double scale[6], bias[6];
    std::istringstream s1(scaleLine), s2(biasLine);
    for (int k = 0; k < 6; ++k) {
        ASSERT_TRUE(bool(s1 >> scale[k])) << scaleLine;
        ASSERT_TRUE(bool(s2 >> bias[k])) << biasLine;
        EXPECT_EQ(bias[k], std::round(bias[k])); // integer biases
        EXPECT_GT(scale[k], 0);
    }
    std::vector<uint8_t> data((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
    ASSERT_EQ(data.size(), size_t(w) * h * 9); // 6 coefficients per pixel, then RGB per pixel
    double sse = 0, n = 0;
    for (int l = 0; l < f.model.count; ++l) {
        const auto L = viewer(f.model.directions[size_t(l)]);
        const double lu = L[0], lv = L[1];
        const double term[6] = {lu * lu, lv * lv, lu * lv, lu, lv, 1};
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const size_t fi = size_t(h - 1 - y) * w + x; // rows stored bottom to top
                double lum = 0;
                for (int k = 0; k < 6; ++k)
                    lum += term[k] * (data[fi * 6 + size_t(k)] - bias[k]) * scale[k];
                for (int c = 0; c < 3; ++c) {
                    const double v =
                        lum / 255.0 * data[size_t(w) * h * 6 + fi * 3 + size_t(c)] / 255.0;
                    const double d =
                        double(display8(v)) - f.ref[size_t(l)][(size_t(y) * w + x) * 3 + size_t(c)];
                    sse += d * d;
                    n += 1;
                }
            }
    }
    const double psnr = psnrOf(sse, n);
    EXPECT_NEAR(psnr, r->exportPsnr, 0.05);
    EXPECT_GT(psnr, r->modelPsnr - 1.0) << "model " << r->modelPsnr;
    EXPECT_GT(psnr, 21.5); // measured 22.7
}

TEST(WebExport, BadBundlePathAndBrokenDirectoryFailWithAMessage) {
    auto& f = fixture();
    auto m = loadBundle(f.dir + "/no_such.relume");
    ASSERT_FALSE(m.isOk());
    EXPECT_NE(m.status().message().find("no_such.relume"), std::string::npos)
        << m.status().message();
    // A directory without info.json, and one whose info.json is not JSON.
    WebReference ref = webReference(f.model);
    auto e = evaluateOpenLime(f.dir + "/empty_dir", ref);
    ASSERT_FALSE(e.isOk());
    EXPECT_NE(e.status().message().find("info.json"), std::string::npos) << e.status().message();
    fs::create_directories(f.dir + "/broken");
    std::ofstream(f.dir + "/broken/info.json") << "{ \"width\": 48, ";
    e = evaluateOpenLime(f.dir + "/broken", ref);
    ASSERT_FALSE(e.isOk());
    EXPECT_NE(e.status().message().find("broken/info.json"), std::string::npos)
        << e.status().message();
    // Options out of range are refused before anything is written.
    WebExportOptions o;
    o.planes = 10;
    auto r = exportOpenLime(ref, f.dir + "/refused", o);
    ASSERT_FALSE(r.isOk());
    EXPECT_NE(r.status().message().find("multiple of 3"), std::string::npos);
    EXPECT_FALSE(fs::exists(f.dir + "/refused"));
}
