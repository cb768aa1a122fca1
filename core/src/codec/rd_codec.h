// The rate-distortion codec's value coders (profile Rd): entropy-coded uniform dead-zone
// quantisers with context modelling, for DCT planes (mean image and eigenimages) and for
// relighting coefficients. Every step is given by the caller: one base step weighted by how much
// an error in that value shows in the images (see encoder_rd.cpp). Layout: CODED_STREAMS.md,
// "Rd plane" and "Rd coefficients". Private to the codec.
#pragma once

#include "relume/status.h"
#include "util/byte_io.h"

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

namespace relume::detail {

// Rounding toward zero of the quantisers (a dead zone wider than the step): an index is
// floor(|x| / step + 0.5 - offset). The Lagrangian trims of the plane coder use lambda in
// units of step^2 per bit.
struct RdQuantiser {
    double acOffset = 0.10; // plane AC and coefficient residuals
    double dcOffset = 0.10; // plane DC residuals
    double lambda = 0.18;   // step^2 per bit, for the trailing-coefficient trim
    // Rate-distortion optimised quantisation of the planes: every index (round(|x| / step), one
    // less, or 0) and the last position of each 8x8 block (0: the block zero) chosen by the
    // error in step^2 + rdoLambda * the bits in the adaptive models as they stand; the plane
    // offsets and the trim are then not used. The light-basis coefficient columns likewise per
    // index (round or one less, 0 from 2). Encoder only: any coder's stream format.
    bool rdoq = false;
    // The slope of the ranks and block modes (encoder_rd.cpp, kRankLambda): one slope for all.
    double rdoLambda = 0.1155; // step^2 per bit
};

// A plane of w x h values (multiples of 8), coded as 8x8 orthonormal DCT blocks in raster order.
// steps[b] is the quantiser step of DCT block b (raster order of the w/8 x h/8 blocks); a block
// whose step is <= 0 is not coded at all and decodes as zeros. The DC of a block is predicted
// from the reconstructed DCs of its left and upper neighbours when they are coded and lie in the
// same group of dcGroup x dcGroup DCT blocks (0: the whole plane).
// recon (optional) receives the decoder's plane; bitsPerBlock (optional) the estimated bits of
// every DCT block.
Status encodeRdPlane(const float* plane, int w, int h, const std::vector<float>& steps, int dcGroup,
                     const RdQuantiser& q, ByteWriter& out, std::vector<float>* recon,
                     std::vector<double>* bitsPerBlock);
// What encodeRdPlane gives in recon and bitsPerBlock, bit for bit, without the stream (the
// encoder's trial passes: no range coding).
Status estimateRdPlane(const float* plane, int w, int h, const std::vector<float>& steps,
                       int dcGroup, const RdQuantiser& q, std::vector<float>* recon,
                       std::vector<double>* bitsPerBlock);
// Whether a plane with these steps codes anything (some step > 0).
bool anyCoded(const std::vector<float>& steps);
// Decodes into out (rows `stride` floats apart); blocks not coded are written as zeros.
Status decodeRdPlane(ByteReader& in, int w, int h, const std::vector<float>& steps, int dcGroup,
                     float* out, size_t stride);

// Plane coder 2 (META method 4's eigenimages): the planes of one channel, component i = plane i,
// in one stream, each as encodeRdPlane codes it but with the models shared and told apart by
// the component and by what component i - 1 coded in the same 8x8 block. A plane whose steps
// are all <= 0 is not coded (planes[i] may then be null) and decodes as zeros; the next plane
// then has no reference.
//
// Plane coder 3 (META methods 7-9's eigenimages, coding.coder 3): plane coder 2 with each sign
// in an adaptive model chosen by the previous component's sign at the same position (in sample
// blocks, neighbouring lights' images, whose DCT signs mostly agree), finer magnitude and
// last-position contexts, the escapes' lengths in an adaptive model, and the DC of an 8x8 block
// predicted across dcGroup borders from neighbours that coding.dcShared also marks (the sample
// blocks, whose planes are the images themselves and continue from tile to tile). A different
// stream: the coder must be the one the stream was written with (CODED_STREAMS.md).
struct PlaneSetCoding {
    int coder = 2;                 // 2 or 3
    std::vector<uint8_t> dcShared; // coder 3: one flag per 8x8 block (raster order), or empty
};
Status encodeRdPlaneSet(const std::vector<const float*>& planes, int w, int h,
                        const std::vector<std::vector<float>>& steps, int dcGroup,
                        const RdQuantiser& q, ByteWriter& out,
                        std::vector<std::vector<float>>* recon,
                        std::vector<std::vector<double>>* bitsPerBlock,
                        const PlaneSetCoding& coding = {});
// planeDone(i) (optional) is called once plane i is written in full, before plane i + 1 is
// decoded: the planes may then share one buffer, which planeDone reads.
Status decodeRdPlaneSet(ByteReader& in, int w, int h, const std::vector<std::vector<float>>& steps,
                        int dcGroup, const std::vector<float*>& out, size_t stride,
                        const PlaneSetCoding& coding = {},
                        const std::function<void(size_t)>& planeDone = {});

// The order in which the light samples' coefficients are coded and how each is predicted.
// Farthest-point order over the directions (the sample nearest the zenith first, then always the
// sample farthest from all coded ones), so that most samples lie between coded ones; each is
// predicted by the inverse-distance weighted mean of the (up to) 3 nearest samples coded
// before it. The first sample has no prediction.
//
// Coefficient coder 2 (META methods 10-11): the same order; each sample predicted by the
// weighted least-squares plane through the (up to) 6 nearest samples coded before it, in the
// tangent plane of its direction (exact for shading linear in the tangent-plane coordinates),
// by coder 1's inverse-distance mean where that fit is ill-posed or extrapolates far; the
// predictions of each level of the order scaled by a gain the stream gives; the residuals'
// models (and signs') chosen by that level and by the neighbours' residuals. CODED_STREAMS.md,
// section 5.
struct LightPath {
    static constexpr int kNeighbours = 3;
    static constexpr int kFitNeighbours = 6; // coder 2
    int coder = 1;                           // 1 or 2 (the COEF streams' coefficient coder)
    std::vector<int> order;
    // Indexed by sample: the samples it is predicted from (-1: none) and their weights.
    std::vector<std::array<int, kNeighbours>> from;
    std::vector<std::array<double, kNeighbours>> weight;
    // Coder 2, indexed by sample: the samples it is predicted from (nearest first, -1: none)
    // and their weights.
    std::vector<std::array<int, kFitNeighbours>> fitFrom;
    std::vector<std::array<double, kFitNeighbours>> fitWeight;
    // Method 3: an orthonormal basis over the samples (m x m, column u = mode u, strongest
    // first; light_transform.h). When set, each block's column is coded in it instead of being
    // predicted along the path.
    std::shared_ptr<const Eigen::MatrixXd> transform;
};
LightPath makeLightPath(const std::vector<Eigen::Vector3d>& directions, int coder = 1);

// One component's coefficients: table[sample * blocks + j] for the `blocks` blocks that keep
// it. Each value is predicted from its path predictor's reconstruction (closed loop) and the
// residual quantised with `step`; with path.transform, each block's column is coded in the
// light basis instead. recon (optional) receives the decoder's table, bitsPerBlock
// (optional) the estimated bits per block.
Status encodeRdCoefficients(const float* table, int samples, int blocks, const LightPath& path,
                            double step, int contextClass, const RdQuantiser& q, ByteWriter& out,
                            std::vector<float>* recon, std::vector<double>* bitsPerBlock);
Status decodeRdCoefficients(ByteReader& in, int samples, int blocks, const LightPath& path,
                            double step, int contextClass, float* table);

} // namespace relume::detail
