#include "panels/preview/gl_preview.h"

#include "session/model_planes.h"
#include "session/tiled_snapshot.h"

#include <QElapsedTimer>
#include <QFile>
#include <QOpenGLBuffer>
#include <QOpenGLContext>
#include <QOpenGLFramebufferObject>
#include <QOpenGLShaderProgram>
#include <QOpenGLVertexArrayObject>

#include "relume/color.h"
#include "relume/deblock.h"
#include "relume/metrics.h"
#include "relume/normals.h"

#include <algorithm>
#include <iterator>

namespace relume::ui {

namespace {
QString readResource(const QString& path) {
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly))
        return {};
    return QString::fromUtf8(f.readAll());
}
} // namespace

GlPreview::GlPreview(QWidget* parent) : QOpenGLWidget(parent) {
    alive_->object = this;
    setMinimumSize(200, 150);
    connect(this, &QOpenGLWidget::frameSwapped, this, &GlPreview::frameReady);
}

GlPreview::~GlPreview() {
    {
        std::lock_guard lock(alive_->mutex);
        alive_->object = nullptr;
    }
    if (streamer_)
        streamer_->cancel();
    // ~QOpenGLWidget destroys the context after this object is no longer a GlPreview: the
    // cleanup connection must not fire then (undefined behaviour; UBSan reports it).
    QObject::disconnect(contextCleanup_);
    if (context()) {
        makeCurrent();
        cleanupGl();
        doneCurrent();
    }
}

QString GlPreview::rendererName() const {
    return renderer_.isEmpty() ? QStringLiteral("OpenGL") : QStringLiteral("OpenGL: ") + renderer_;
}

void GlPreview::fail(const QString& reason) {
    if (!error_.isEmpty())
        return;
    error_ = reason;
    emit glFailed(reason);
}

void GlPreview::setState(const PreviewState& s) {
    const auto model = s.snapshot ? s.snapshot->model : nullptr;
    if (model != uploadedModel_)
        modelDirty_ = true;
    coeffDirty_ = true; // combine() is cheap; the lights usually changed
    if (s.original.cacheKey() != state_.original.cacheKey())
        originalDirty_ = true;
    if (s.normals != uploadedNormals_)
        normalsDirty_ = true;
    state_ = s;
    ++stateSerial_;
    updateTilePlan();
    update();
}

void GlPreview::setView(const PreviewView& view) {
    state_.view = view;
    updateTilePlan();
    update();
}

QSize GlPreview::imageSize() const {
    return state_.snapshot ? previewImageSize(*state_.snapshot) : QSize();
}

bool GlPreview::upToDate() const {
    return error_.isEmpty() && glReady_ && drawnSerial_ == stateSerial_ && !modelDirty_;
}

void GlPreview::initializeGL() {
    initializeOpenGLFunctions();
    QObject::disconnect(contextCleanup_);
    contextCleanup_ = connect(context(), &QOpenGLContext::aboutToBeDestroyed, this, [this] {
        makeCurrent();
        cleanupGl();
        doneCurrent();
    });
    renderer_ = QString::fromLatin1(reinterpret_cast<const char*>(glGetString(GL_RENDERER)));
    program_ = std::make_unique<QOpenGLShaderProgram>();
    const QString vs = readResource(QStringLiteral(":/relume/shaders/relight.vert"));
    const QString fs = readResource(QStringLiteral(":/relume/shaders/relight.frag"));
    if (vs.isEmpty() || fs.isEmpty()) {
        fail(tr("the preview shaders are missing from the resources"));
        return;
    }
    if (!program_->addShaderFromSourceCode(QOpenGLShader::Vertex, vs) ||
        !program_->addShaderFromSourceCode(QOpenGLShader::Fragment, fs) || !program_->link()) {
        fail(tr("the preview shaders did not compile: %1").arg(program_->log()));
        return;
    }
    vao_ = std::make_unique<QOpenGLVertexArrayObject>();
    vao_->create();
    vao_->bind();
    vbo_ = std::make_unique<QOpenGLBuffer>(QOpenGLBuffer::VertexBuffer);
    vbo_->create();
    vbo_->bind();
    const float corners[8] = {0, 0, 1, 0, 0, 1, 1, 1};
    vbo_->allocate(corners, sizeof(corners));
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
    vao_->release();
    GLuint tex[6];
    glGenTextures(6, tex);
    texEigen_ = tex[0];
    texCoeff_ = tex[1];
    texMean_ = tex[2];
    texOriginal_ = tex[3];
    texLightCoeff_ = tex[4];
    texNormals_ = tex[5];
    for (GLuint t : {texEigen_, texCoeff_, texLightCoeff_}) {
        glBindTexture(GL_TEXTURE_2D_ARRAY, t);
        glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    }
    // Complete from the start (a linear-domain model never fills it).
    const float none[4] = {0, 0, 0, 0};
    glBindTexture(GL_TEXTURE_2D_ARRAY, texLightCoeff_);
    glTexImage3D(GL_TEXTURE_2D_ARRAY, 0, GL_RGBA32F, 1, 1, 1, 0, GL_RGBA, GL_FLOAT, none);
    for (GLuint t : {texMean_, texOriginal_, texNormals_}) {
        glBindTexture(GL_TEXTURE_2D, t);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    }
    // Complete from the start (no normals yet).
    glBindTexture(GL_TEXTURE_2D, texNormals_);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, 1, 1, 0, GL_RGBA, GL_FLOAT, none);
    modelDirty_ = coeffDirty_ = originalDirty_ = normalsDirty_ = true;
    uploadedModel_.reset();
    uploadedNormals_.reset();
    haveNormals_ = false;
    glReady_ = glGetError() == GL_NO_ERROR;
    if (!glReady_)
        fail(tr("OpenGL setup failed"));
}

void GlPreview::cleanupGl() {
    if (!glReady_)
        return;
    releaseTiles();
    const GLuint tex[6] = {texEigen_,    texCoeff_,      texMean_,
                           texOriginal_, texLightCoeff_, texNormals_};
    glDeleteTextures(6, tex);
    texEigen_ = texCoeff_ = texMean_ = texOriginal_ = texLightCoeff_ = texNormals_ = 0;
    uploadedNormals_.reset();
    haveNormals_ = false;
    vbo_.reset();
    vao_.reset();
    program_.reset();
    uploadedModel_.reset();
    glReady_ = false;
}

bool GlPreview::uploadModel() {
    modelDirty_ = false;
    uploadedModel_ = state_.snapshot ? state_.snapshot->model : nullptr;
    if (!uploadedModel_)
        return false;
    const auto& m = *uploadedModel_;
    const int pw = m.layout.paddedWidth, ph = m.layout.paddedHeight, comps = m.components();
    GLint maxSize = 0, maxLayers = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxSize);
    glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &maxLayers);
    if (pw > maxSize || ph > maxSize || comps > maxLayers) {
        fail(tr("the model (%1 x %2, %3 components) exceeds this GPU's texture limits (%4, %5 "
                "layers)")
                 .arg(pw)
                 .arg(ph)
                 .arg(comps)
                 .arg(maxSize)
                 .arg(maxLayers));
        return false;
    }
    const bool packed = !m.hasPlanes() && m.packed(); // planes built layer by layer
    if ((!packed && m.eigenRgb.size() < size_t(comps) * pw * ph * 3) ||
        m.meanRgb.size() < size_t(pw) * ph * 3) {
        fail(tr("the model has no RGB planes"));
        return false;
    }
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glBindTexture(GL_TEXTURE_2D_ARRAY, texEigen_);
    glTexImage3D(GL_TEXTURE_2D_ARRAY, 0, GL_RGB32F, pw, ph, std::max(1, comps), 0, GL_RGB, GL_FLOAT,
                 comps > 0 && !packed ? m.eigenRgb.data() : nullptr);
    if (packed) {
        std::vector<float> layer;
        for (int j = 0; j < comps; ++j)
            glTexSubImage3D(GL_TEXTURE_2D_ARRAY, 0, 0, 0, j, pw, ph, 1, GL_RGB, GL_FLOAT,
                            eigenPlaneRgb(m, j, layer));
    }
    glBindTexture(GL_TEXTURE_2D, texMean_);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB32F, pw, ph, 0, GL_RGB, GL_FLOAT, m.meanRgb.data());
    if (glGetError() != GL_NO_ERROR) {
        fail(tr("uploading the model to the GPU failed (out of memory?)"));
        return false;
    }
    coeffDirty_ = true;
    return true;
}

void GlPreview::uploadCoefficients() {
    coeffDirty_ = false;
    if (!state_.snapshot || !state_.snapshot->engine)
        return;
    uploadCoefficientsFor(*state_.snapshot->engine, *uploadedModel_);
}

void GlPreview::uploadCoefficientsFor(const relume::RelightEngine& engine, const relume::Model& m) {
    const auto comb = engine.combine(state_.lights);
    const int comps = m.components(), blocks = m.layout.count();
    if (m.domain != relume::CodedDomain::Linear) {
        uploadLightCoefficients(m, comb);
        return;
    }
    std::copy_n(comb.meanWeight, 3, meanWeight_);
    // [(channel * comps + comp) * blocks + block] -> layer comp, texel block, RGB.
    std::vector<float> tex(size_t(std::max(1, comps)) * blocks * 3, 0.0f);
    if (comb.coeff.size() >= size_t(3) * comps * blocks)
        for (int c = 0; c < 3; ++c)
            for (int j = 0; j < comps; ++j) {
                const float* src = comb.coeff.data() + (size_t(c) * comps + j) * blocks;
                float* dst = tex.data() + size_t(j) * blocks * 3 + c;
                for (int b = 0; b < blocks; ++b)
                    dst[size_t(b) * 3] = src[b];
            }
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glBindTexture(GL_TEXTURE_2D_ARRAY, texCoeff_);
    glTexImage3D(GL_TEXTURE_2D_ARRAY, 0, GL_RGB32F, m.layout.blocksX, m.layout.blocksY,
                 std::max(1, comps), 0, GL_RGB, GL_FLOAT, tex.data());
}

// Per light: layer comp, texel (block x, group * blocksY + block y), channel light % 4, where
// group = light / 4.
void GlPreview::uploadLightCoefficients(const relume::Model& m,
                                        const relume::LightCombination& comb) {
    const int comps = m.components(), blocks = m.layout.count();
    const int bw = m.layout.blocksX, bh = m.layout.blocksY;
    const int lights = comb.lights;
    if (lights > kMaxLights) {
        fail(tr("%1 lights: the OpenGL preview draws at most %2 on a model coded in the %3 "
                "domain")
                 .arg(lights)
                 .arg(kMaxLights)
                 .arg(QString::fromLatin1(relume::codedDomainName(m.domain))));
        return;
    }
    const int groups = (lights + 3) / 4, rows = std::max(1, groups) * bh;
    GLint maxSize = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxSize);
    if (rows > maxSize) {
        fail(tr("%1 lights need a %2-texel coefficient texture; this GPU's limit is %3")
                 .arg(lights)
                 .arg(rows)
                 .arg(maxSize));
        return;
    }
    lightGroups_ = groups;
    std::fill(std::begin(lightMean_), std::end(lightMean_), 0.0f);
    for (auto& channel : lightRgb_)
        std::fill(std::begin(channel), std::end(channel), 0.0f);
    std::vector<float> tex(size_t(std::max(1, comps)) * rows * bw * 4, 0.0f);
    const bool complete = comb.lightMean.size() >= size_t(lights) &&
                          comb.lightRgb.size() >= size_t(lights) * 3 &&
                          comb.lightCoeff.size() >= size_t(lights) * comps * blocks;
    for (int l = 0; l < lights && complete; ++l) {
        lightMean_[l] = comb.lightMean[size_t(l)];
        for (int c = 0; c < 3; ++c)
            lightRgb_[c][l] = comb.lightRgb[size_t(l) * 3 + size_t(c)];
        const int group = l / 4, lane = l % 4;
        for (int j = 0; j < comps; ++j) {
            const float* src = comb.lightCoeff.data() + (size_t(l) * comps + j) * blocks;
            for (int b = 0; b < blocks; ++b) {
                const int row = group * bh + b / bw, col = b % bw;
                tex[((size_t(j) * rows + size_t(row)) * bw + size_t(col)) * 4 + size_t(lane)] =
                    src[b];
            }
        }
    }
    if (!complete)
        lightGroups_ = 0;
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glBindTexture(GL_TEXTURE_2D_ARRAY, texLightCoeff_);
    glTexImage3D(GL_TEXTURE_2D_ARRAY, 0, GL_RGBA32F, bw, rows, std::max(1, comps), 0, GL_RGBA,
                 GL_FLOAT, tex.data());
}

void GlPreview::uploadOriginal() {
    originalDirty_ = false;
    haveOriginal_ = false;
    if (state_.original.isNull())
        return;
    const QImage img = state_.original.convertToFormat(QImage::Format_RGB888);
    std::vector<uchar> packed(size_t(img.width()) * img.height() * 3);
    for (int y = 0; y < img.height(); ++y)
        std::copy_n(img.constScanLine(y), img.width() * 3,
                    packed.data() + size_t(y) * img.width() * 3);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glBindTexture(GL_TEXTURE_2D, texOriginal_);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, img.width(), img.height(), 0, GL_RGB, GL_UNSIGNED_BYTE,
                 packed.data());
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    haveOriginal_ = true;
}

// The normal map: RGBA32F, the unit normal and 1 where it is valid (0: no highlight).
void GlPreview::uploadNormals() {
    normalsDirty_ = false;
    uploadedNormals_ = state_.normals;
    haveNormals_ = false;
    if (!uploadedNormals_ || uploadedNormals_->empty())
        return;
    const relume::NormalMap& n = *uploadedNormals_;
    std::vector<float> rgba(size_t(n.width) * n.height * 4);
    for (size_t i = 0; i < n.normal.size(); ++i) {
        rgba[i * 4 + 0] = n.normal[i].x();
        rgba[i * 4 + 1] = n.normal[i].y();
        rgba[i * 4 + 2] = n.normal[i].z();
        rgba[i * 4 + 3] = n.valid[i] ? 1.0f : 0.0f;
    }
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glBindTexture(GL_TEXTURE_2D, texNormals_);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, n.width, n.height, 0, GL_RGBA, GL_FLOAT,
                 rgba.data());
    haveNormals_ = glGetError() == GL_NO_ERROR;
}

// The uniforms of the display step and of the specular highlight (the program bound).
void GlPreview::setDisplayUniforms(const relume::Model& m, bool specular) {
    program_->setUniformValue("uGain", float(std::exp2(state_.exposureEv)));
    program_->setUniformValue("uWhite", state_.whiteBalance.x(), state_.whiteBalance.y(),
                              state_.whiteBalance.z());
    program_->setUniformValue(
        "uOriginalSrgb",
        relume::displayTransfer(m.sourceFormat, m.transfer) == relume::Transfer::SRGB ? 1 : 0);
    glActiveTexture(GL_TEXTURE5);
    glBindTexture(GL_TEXTURE_2D, texNormals_);
    program_->setUniformValue("uNormals", 5);
    const bool on = specular && haveNormals_ && uploadedNormals_ &&
                    uploadedNormals_->width == m.layout.width &&
                    uploadedNormals_->height == m.layout.height;
    GLfloat l[kMaxLights][3] = {}, h[kMaxLights][3] = {}, rgb[kMaxLights][3] = {};
    int count = 0;
    for (const relume::Light& light : state_.lights) {
        const double len = light.dir.norm();
        if (!on || count >= kMaxLights || !(len > 0) || !std::isfinite(len))
            continue;
        const Eigen::Vector3f d = (light.dir / len).cast<float>();
        const Eigen::Vector3f hv = (d + Eigen::Vector3f(0, 0, 1)).normalized();
        const Eigen::Vector3f c = (light.color * light.intensity).cast<float>();
        if (!hv.allFinite() || !c.allFinite())
            continue;
        for (int k = 0; k < 3; ++k) {
            l[count][k] = d[k];
            h[count][k] = hv[k];
            rgb[count][k] = c[k];
        }
        ++count;
    }
    program_->setUniformValue("uSpecLights", count);
    program_->setUniformValueArray("uSpecL", &l[0][0], kMaxLights, 3);
    program_->setUniformValueArray("uSpecH", &h[0][0], kMaxLights, 3);
    program_->setUniformValueArray("uSpecRgb", &rgb[0][0], kMaxLights, 3);
    program_->setUniformValue("uSpecStrength", float(std::max(0.0, state_.specular.strength)));
    program_->setUniformValue("uSpecExponent", float(std::max(0.0, state_.specular.exponent)));
}

// Binds the program, the quad and the model's textures, and sets the uniforms every relighting
// draw needs (the current light combination's mean weights included).
void GlPreview::bindRelight(const relume::Model& m) {
    program_->bind();
    vao_->bind();
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D_ARRAY, texEigen_);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D_ARRAY, texCoeff_);
    glActiveTexture(GL_TEXTURE2);
    glBindTexture(GL_TEXTURE_2D, texMean_);
    program_->setUniformValue("uEigen", 0);
    program_->setUniformValue("uCoeff", 1);
    program_->setUniformValue("uMean", 2);
    program_->setUniformValue("uMeanWeight", meanWeight_[0], meanWeight_[1], meanWeight_[2]);
    program_->setUniformValue("uComponents", m.components());
    program_->setUniformValue("uBlock", m.layout.block);
    glUniform2i(program_->uniformLocation("uSize"), m.layout.width, m.layout.height);
    // The coded domain's curve (0: linear, the lights summed in coefficient space).
    const int domain = m.domain == relume::CodedDomain::Log      ? 3
                       : m.domain == relume::CodedDomain::Linear ? 0
                       : m.transfer == relume::Transfer::SRGB    ? 1
                                                                 : 2;
    program_->setUniformValue("uDomain", domain);
    glActiveTexture(GL_TEXTURE4);
    glBindTexture(GL_TEXTURE_2D_ARRAY, texLightCoeff_);
    program_->setUniformValue("uLightCoeff", 4);
    program_->setUniformValue("uLightGroups", domain == 0 ? 0 : lightGroups_);
    program_->setUniformValue("uBlocksY", m.layout.blocksY);
    program_->setUniformValueArray("uLightMean", lightMean_, kMaxLights / 4, 4);
    program_->setUniformValueArray("uLightR", lightRgb_[0], kMaxLights / 4, 4);
    program_->setUniformValueArray("uLightG", lightRgb_[1], kMaxLights / 4, 4);
    program_->setUniformValueArray("uLightB", lightRgb_[2], kMaxLights / 4, 4);
    // Each light deblocked in the coded domain, as the CPU engine (off: threshold 0).
    const relume::DeblockParams db = relume::deblockParams(m);
    const bool deblock = domain != 0 && db.active();
    program_->setUniformValue("uDbThreshold", deblock ? db.threshold : 0.0f);
    program_->setUniformValue("uDbFlat", db.flat);
    program_->setUniformValue("uDbClip", db.clip);
    program_->setUniformValue("uDbStrength", db.strength);
}

void GlPreview::drawQuad(const QRectF& r, QSize vp, int mode, const QRectF& uv) {
    // Pixel rect (y down) -> normalised device coordinates (y up).
    const float x0 = float(2.0 * r.left() / vp.width() - 1.0);
    const float x1 = float(2.0 * r.right() / vp.width() - 1.0);
    const float y0 = float(1.0 - 2.0 * r.bottom() / vp.height());
    const float y1 = float(1.0 - 2.0 * r.top() / vp.height());
    program_->setUniformValue("uRect", x0, y0, x1, y1);
    program_->setUniformValue("uUv", float(uv.left()), float(uv.top()), float(uv.right()),
                              float(uv.bottom()));
    program_->setUniformValue("uMode", mode);
    glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
}

void GlPreview::paintGL() {
    QElapsedTimer timer;
    glClearColor(0.16f, 0.16f, 0.17f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    if (!glReady_ || !error_.isEmpty())
        return;
    if (modelDirty_ && !uploadModel()) {
        drawnSerial_ = stateSerial_;
        return;
    }
    if (!uploadedModel_) {
        drawnSerial_ = stateSerial_;
        return;
    }
    if (coeffDirty_)
        uploadCoefficients();
    if (originalDirty_)
        uploadOriginal();
    if (normalsDirty_)
        uploadNormals();
    const auto& m = *uploadedModel_;
    timer.start();                   // the draw, without the uploads
    const QSize image = imageSize(); // a tiled bundle's overview is drawn over the whole image
    const qreal dpr = devicePixelRatioF();
    const QSize vp(int(width() * dpr), int(height() * dpr));
    const bool needOriginal = comparesOriginal(state_.mode) && haveOriginal_;
    const PreviewMode mode = needOriginal ? state_.mode : PreviewMode::Relit;
    // The shared geometry in logical pixels (as the overlay and the CPU preview), then device.
    std::vector<QRectF> rects = previewRects(size(), image, mode, haveOriginal_, state_.view);
    for (QRectF& r : rects)
        r = QRectF(r.topLeft() * dpr, r.size() * dpr);
    const bool normalsShown = state_.mode == PreviewMode::Normals && haveNormals_;

    bindRelight(m);
    glActiveTexture(GL_TEXTURE3);
    glBindTexture(GL_TEXTURE_2D, texOriginal_);
    program_->setUniformValue("uOriginal", 3);
    setDisplayUniforms(m, state_.mode == PreviewMode::Specular);
    program_->setUniformValue("uOriginalScale", state_.originalScale.x(), state_.originalScale.y(),
                              state_.originalScale.z());
    differenceGain_ = 0;
    if (mode == PreviewMode::Difference) {
        differenceGain_ = measureDifferenceGain(m);
        glViewport(0, 0, vp.width(), vp.height());
        bindRelight(m);
        setDisplayUniforms(m, false);
    }
    program_->setUniformValue("uDiffGain", float(std::max(1.0, differenceGain_)));
    if (!rects.empty()) {
        drawQuad(rects[0], vp, normalsShown ? 4 : mode == PreviewMode::Difference ? 2 : 0);
        if (rects.size() > 1)
            drawQuad(rects[1], vp, 1);
        if (mode == PreviewMode::Split) {
            // The captured image right of the divider, over the relit one.
            const QRectF& r = rects[0];
            const double at =
                r.left() + std::round(std::clamp(state_.split, 0.0, 1.0) * image.width()) *
                               r.width() / image.width();
            const int x0 = std::max(0, int(std::lround(at)));
            glEnable(GL_SCISSOR_TEST);
            glScissor(x0, 0, std::max(0, vp.width() - x0), vp.height());
            drawQuad(r, vp, 1);
            glDisable(GL_SCISSOR_TEST);
        }
    }
    drawTiles(vp, dpr); // a tiled bundle's visible tiles at full resolution, over the overview
    vao_->release();
    program_->release();
    glFinish(); // so that the time is the GPU's too
    frameSeconds_ = double(timer.nsecsElapsed()) * 1e-9;
    drawnSerial_ = stateSerial_;
}

float GlPreview::measureDifferenceGain(const relume::Model& m) {
    const int w = m.layout.width, h = m.layout.height;
    const GLuint screen = defaultFramebufferObject();
    QOpenGLFramebufferObject fbo(w, h); // RGBA8: the display's 8-bit levels
    fbo.bind();
    glViewport(0, 0, w, h);
    program_->setUniformValue("uDiffGain", 1.0f);
    drawQuad(QRectF(0, 0, w, h), QSize(w, h), 2);
    std::vector<uchar> rgba(size_t(w) * h * 4);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    fbo.release();
    glBindFramebuffer(GL_FRAMEBUFFER, screen);
    std::vector<uint64_t> histogram(256, 0);
    for (size_t i = 0; i < size_t(w) * h; ++i)
        for (int c = 0; c < 3; ++c)
            ++histogram[rgba[i * 4 + size_t(c)]];
    return autoDifferenceGain(histogram);
}

relume::ImageF GlPreview::renderLinear() {
    relume::ImageF out;
    if (!isValid() || !glReady_)
        return out;
    makeCurrent();
    if (modelDirty_)
        uploadModel();
    if (!uploadedModel_ || !error_.isEmpty()) {
        doneCurrent();
        return out;
    }
    if (coeffDirty_)
        uploadCoefficients();
    if (normalsDirty_)
        uploadNormals();
    const auto& m = *uploadedModel_;
    const int w = m.layout.width, h = m.layout.height;
    QOpenGLFramebufferObjectFormat fmt;
    fmt.setInternalTextureFormat(GL_RGBA32F);
    QOpenGLFramebufferObject fbo(w, h, fmt);
    fbo.bind();
    glViewport(0, 0, w, h);
    bindRelight(m);
    setDisplayUniforms(m, state_.mode == PreviewMode::Specular);
    drawQuad(QRectF(0, 0, w, h), QSize(w, h), 3);
    std::vector<float> rgba(size_t(w) * h * 4);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, rgba.data());
    vao_->release();
    program_->release();
    fbo.release();
    doneCurrent();
    out = relume::ImageF(w, h, 3);
    for (int y = 0; y < h; ++y) // GL rows start at the bottom
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c)
                out.at(x, y, c) = rgba[(size_t(h - 1 - y) * w + x) * 4 + c];
    return out;
}

double GlPreview::benchmarkFrames(const std::vector<std::vector<relume::Light>>& frames) {
    if (!isValid() || !glReady_ || frames.empty())
        return 0.0;
    makeCurrent();
    if (modelDirty_)
        uploadModel();
    if (!uploadedModel_ || !error_.isEmpty()) {
        doneCurrent();
        return 0.0;
    }
    const auto& m = *uploadedModel_;
    const int w = m.layout.width, h = m.layout.height;
    QOpenGLFramebufferObject fbo(w, h); // RGBA8, as a window's framebuffer
    fbo.bind();
    glViewport(0, 0, w, h);
    const std::vector<relume::Light> shown = state_.lights;
    std::vector<double> seconds;
    for (size_t i = 0; i <= frames.size(); ++i) {
        QElapsedTimer timer;
        timer.start();
        state_.lights = frames[i == 0 ? 0 : i - 1];
        uploadCoefficients();
        bindRelight(m);
        program_->setUniformValue("uGain", 1.0f);
        program_->setUniformValue("uWhite", 1.0f, 1.0f, 1.0f);
        program_->setUniformValue("uSpecLights", 0);
        drawQuad(QRectF(0, 0, w, h), QSize(w, h), 0);
        vao_->release();
        program_->release();
        glFinish();
        if (i > 0)
            seconds.push_back(double(timer.nsecsElapsed()) * 1e-9);
    }
    fbo.release();
    doneCurrent();
    state_.lights = shown;
    coeffDirty_ = true; // the widget's own state is drawn again on the next paint
    update();
    std::sort(seconds.begin(), seconds.end());
    return seconds[seconds.size() / 2];
}

} // namespace relume::ui
