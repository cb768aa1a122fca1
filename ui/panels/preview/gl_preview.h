// The OpenGL relighting preview. The model's eigenimages (RGB, in its coded domain) live in a
// texture array, the mean in a texture, the light combination's per-block coefficients in a
// second texture array; the fragment shader sums them in float. Changing the lights re-uploads
// only the small coefficient array. A model coded in linear radiance gets the lights summed in
// coefficient space (one coefficient set); any other domain one coefficient set per light (up
// to kMaxLights), which the shader rebuilds, clamps, takes to linear and weights one by one, as
// the CPU engine does. The display adjustments (exposure, white balance) and the sRGB encoding
// are the shader's last step; the normal map (Normals, Specular) is a float texture, and the
// specular highlight is added per light from it, as relume::addSpecular.
#pragma once

#include "panels/preview/preview_surface.h"
#include "session/tile_streamer.h"

#include <QOpenGLExtraFunctions>
#include <QOpenGLWidget>

#include <memory>
#include <unordered_map>

class QOpenGLShaderProgram;
class QOpenGLVertexArrayObject;
class QOpenGLBuffer;

namespace relume::ui {

class GlPreview : public QOpenGLWidget, protected QOpenGLExtraFunctions, public PreviewSurface {
    Q_OBJECT
public:
    // Lights the per-light path (a model not coded in linear radiance) draws: the studio's
    // limit (LightsModel::kMaxLights). More fail the preview over to the CPU engine.
    static constexpr int kMaxLights = 16;

    explicit GlPreview(QWidget* parent = nullptr);
    ~GlPreview() override;

    QWidget* widget() override { return this; }
    void setState(const PreviewState& state) override;
    bool upToDate() const override;
    QString rendererName() const override;
    double lastFrameSeconds() const override { return frameSeconds_; }
    void setView(const PreviewView& view) override;
    double differenceGain() const override { return differenceGain_; }
    QSize imageSize() const override;
    TileStatus tileStatus() const override;

    // Renders the current state's relit image (in Specular mode with the highlight added),
    // unclamped linear RGB, before the display adjustments, at the model's size into a float
    // framebuffer and reads it back (tests compare it with the CPU engine).
    relume::ImageF renderLinear();
    bool failed() const { return !error_.isEmpty(); }

    // Frame-rate benchmark: for each entry of `frames` (a set of lights), what a light drag
    // costs: combine the lights into coefficients, upload them, and draw the relit,
    // display-encoded image at the model's size into an offscreen framebuffer, glFinish. The
    // first frame warms up and is not timed. Returns the median seconds of one frame (0 when
    // OpenGL is not ready).
    double benchmarkFrames(const std::vector<std::vector<relume::Light>>& frames);

    QSize sizeHint() const override { return {640, 480}; }
    QSize minimumSizeHint() const override { return {200, 150}; }

signals:
    void frameReady();
    // Shaders, textures or limits failed: the panel switches to the CPU preview.
    void glFailed(const QString& reason);

protected:
    void initializeGL() override;
    void paintGL() override;
    void resizeGL(int w, int h) override;

private:
    void cleanupGl();
    bool uploadModel();
    void uploadCoefficients();
    void uploadCoefficientsFor(const relume::RelightEngine& engine, const relume::Model& m);
    void uploadLightCoefficients(const relume::Model& m, const relume::LightCombination& comb);
    void uploadOriginal();
    void uploadNormals();
    void setDisplayUniforms(const relume::Model& m, bool specular);
    void fail(const QString& reason);
    void bindRelight(const relume::Model& m);
    // `uv`: the part of the model the quad shows (image fractions; all of it by default).
    void drawQuad(const QRectF& rect, QSize viewport, int mode,
                  const QRectF& uv = QRectF(0, 0, 1, 1));
    // Difference: draws |relit - original| at gain 1 at the model's size offscreen, reads it
    // back and returns the automatic gain (autoDifferenceGain) of its histogram.
    float measureDifferenceGain(const relume::Model& m);

    // gl_preview_tiles.cpp: a tiled bundle's full-resolution tiles, streamed into textures of
    // their own and relit by the same shader over the overview, the visible ones only.
    struct GlTile {
        GLuint eigen = 0, coeff = 0, mean = 0, lightCoeff = 0;
        uint64_t bytes = 0;
        quint64 used = 0, coeffSerial = 0;
        uint64_t tileSerial = 0; // the DecodedTile uploaded
        float meanWeight[3] = {0, 0, 0};
        int lightGroups = 0;
        float lightMean[kMaxLights] = {};
        float lightRgb[3][kMaxLights] = {};
    };
    static constexpr uint64_t kTileTextureBytes = uint64_t(768) << 20; // GPU cap of the tiles
    void updateTilePlan();
    void drawTiles(QSize viewport, double dpr);
    bool uploadTile(const DecodedTile& tile, GlTile& g);
    void releaseTiles(); // the context current
    std::shared_ptr<TileStreamer> streamer_;
    std::shared_ptr<Liveness> alive_ = std::make_shared<Liveness>();
    TilePlan tilePlan_;
    std::vector<int> requestedTiles_;
    std::unordered_map<int, TilePtr> readyTiles_;
    std::unordered_map<int, GlTile> glTiles_;
    uint64_t glTileBytes_ = 0;
    quint64 tileClock_ = 0;
    int tilesShown_ = 0, tilesSeamed_ = 0;
    bool tilesStale_ = false;    // textures of another bundle to release
    bool overviewFirst_ = false; // a new bundle's first frame: the overview alone, at once

    PreviewState state_;
    std::shared_ptr<const relume::Model> uploadedModel_;
    bool modelDirty_ = true, coeffDirty_ = true, originalDirty_ = true, normalsDirty_ = true;
    std::shared_ptr<const relume::NormalMap> uploadedNormals_;
    float meanWeight_[3] = {0, 0, 0};
    // Per-light path: ceil(lights / 4) groups; the mean's weight and intensity x colour of each
    // light (zero past the last).
    int lightGroups_ = 0;
    float lightMean_[kMaxLights] = {};
    float lightRgb_[3][kMaxLights] = {};
    quint64 stateSerial_ = 0, drawnSerial_ = 0;
    double frameSeconds_ = 0;
    double differenceGain_ = 0;
    QString error_, renderer_;

    bool glReady_ = false;
    QMetaObject::Connection contextCleanup_;
    std::unique_ptr<QOpenGLShaderProgram> program_;
    std::unique_ptr<QOpenGLVertexArrayObject> vao_;
    std::unique_ptr<QOpenGLBuffer> vbo_;
    GLuint texEigen_ = 0, texCoeff_ = 0, texMean_ = 0, texOriginal_ = 0, texLightCoeff_ = 0,
           texNormals_ = 0;
    bool haveOriginal_ = false, haveNormals_ = false;
};

} // namespace relume::ui
