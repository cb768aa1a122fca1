// Light directions from a reflective sphere in the frame (highlight RTI). A capture without a
// light file holds a black glossy sphere: in each image the light's specular highlight on it
// gives the light's direction by mirror reflection. The camera is taken as orthographic, looking
// down -z: the view direction is v = (0, 0, 1), and a highlight at normal n means the light
// l = 2 (n.v) n - v (x right, y up, z toward the camera, as in a .lp file).
//
// Pixel coordinates: x right, y down, the centre of the top-left pixel at (0, 0) (a pixel's
// centre is at its integer column and row, as image viewers show them).
#pragma once

#include "relume/image_io.h"
#include "relume/progress.h"
#include "relume/status.h"

#include <Eigen/Core>
#include <string>
#include <vector>

namespace relume {

struct SphereCircle {
    double cx = 0, cy = 0, radius = 0;
};

// Linear luminance, row major.
struct GrayImage {
    int width = 0, height = 0;
    std::vector<float> data;
    float at(int x, int y) const { return data[size_t(y) * size_t(width) + size_t(x)]; }
};

// The linear luminance of an image as read: 8- and 16-bit files taken as sRGB-encoded, float
// files as linear; one channel is grey, two are grey and alpha, three or more RGB (Rec. 709).
GrayImage linearLuminance(const RawImage& image);

// What a highlight must be. Luminance is linear, 1 = white.
struct HighlightOptions {
    double threshold = 0.3;      // the blob: above background + threshold * (peak - background)
    double fineThreshold = 0.05; // its centre: over the blob grown down to this (and near it)
    double minPeak = 0.15;       // the brightest pixel on the sphere must reach this
    double minContrast = 4.0;    // ... and this many times the sphere's median (its background)
    double maxSpreadDeg = 10.0;  // RMS angle of the blob's normals around its centre
    double rim = 0.97;           // searched within this fraction of the radius (and 1 px inside)
};

struct Highlight {
    bool found = false;
    std::string reason;  // why there is none (found: empty)
    double x = 0, y = 0; // the highlight's centre in the image, pixels
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();    // the sphere's normal there
    Eigen::Vector3d direction = Eigen::Vector3d::UnitZ(); // the light, unit length
    // 0..1: the product of the highlight's strength, its compactness, its share of the bright
    // blobs on the sphere, and the conditioning of its place (low past 45 degrees from the
    // sphere's centre, where the normal changes fast with the position, and at the rim).
    double confidence = 0;
    double peak = 0, background = 0; // the brightest and the median luminance on the sphere
    double spreadDeg = 0;            // RMS angle of the blob's normals around its centre
    int pixels = 0;                  // in the blob
    int blobs = 0;                   // bright blobs on the sphere (1: only the highlight)
};

// The sphere's outward normal under image point (x, y) (clamped to the rim outside the circle).
Eigen::Vector3d sphereNormalAt(const SphereCircle& circle, double x, double y);
// The light that puts the highlight at normal n: 2 (n.v) n - v with v = (0, 0, 1).
Eigen::Vector3d mirrorLight(const Eigen::Vector3d& normal);
// Where the highlight of a light falls (the normal halfway between the light and the view);
// false for a light straight from behind (no highlight the camera sees).
bool highlightPoint(const SphereCircle& circle, const Eigen::Vector3d& light, double& x, double& y);
// Light elevation above the image plane, degrees.
double elevationDeg(const Eigen::Vector3d& direction);

// The highlight in one image: the brightest blob of pixels near the peak inside the circle, its
// centre taken on the sphere (the mean of its pixels' normals, weighted by brightness above the
// threshold and by each pixel's area on the sphere). None (with the reason) when the sphere
// holds no bright enough pixel, nothing that stands out of its background, or a blob too spread
// out to be a light's mirror image.
Highlight findHighlight(const GrayImage& image, const SphereCircle& circle,
                        const HighlightOptions& options = {});

struct SphereDetection {
    SphereCircle circle;
    double edgeCoverage = 0; // share of the circle's edge seen in the summary image
    int highlightImages = 0; // of the images checked, how many hold a highlight in the circle
    int checkedImages = 0;
    std::string source;           // "max image" or "median image": where the edge was found
    double fitRmsPixels = -1;     // RMS distance of the edge points to the refined circle
    int edgePoints = 0;           // edge points the refined circle was fitted to (0: not refined)
    std::string describe() const; // one line: the circle and the evidence
};

// Finds the sphere in a stack of same-size images: circles searched (gradient Hough) on the
// per-pixel max and median images, each candidate scored by how much of its edge is seen and
// in how many images it holds a highlight; the best refined to sub-pixel accuracy on the
// full-resolution max image. An error when no circle is convincing.
Result<SphereDetection> detectSphere(const std::vector<GrayImage>& images);

struct SphereLightsOptions {
    bool autoDetect = true; // false: circle is given
    SphereCircle circle;
    HighlightOptions highlight;
    int threads = 0; // <= 0: all cores
};

struct SphereLightsResult {
    SphereCircle circle;
    bool detected = false;     // the circle was found by detectSphere
    SphereDetection detection; // when detected
    int width = 0, height = 0;
    std::vector<std::string> paths;    // as given
    std::vector<Highlight> highlights; // one per path
    int found() const;
};

// Reads the images (all of one size; an error names the odd one), finds or takes the sphere
// and each image's highlight. Stages "read" (only when detecting) and "highlights".
Result<SphereLightsResult> lightsFromSphere(const std::vector<std::string>& paths,
                                            const SphereLightsOptions& options,
                                            const ProgressFn& progress = {});

// The image files of a folder (by extension: png, jpg, jpeg, tif, tiff, exr, bmp, tga, hdr),
// sorted by name.
Result<std::vector<std::string>> listImageFiles(const std::string& folder);

// Writes the .lp (atomically) with the images whose highlight was found and whose confidence
// reaches minConfidence; names relative to the .lp's folder. written: how many lines.
Status writeSphereLightFile(const std::string& lpPath, const SphereLightsResult& result,
                            double minConfidence, int* written = nullptr);

} // namespace relume
