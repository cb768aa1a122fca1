// The OpenGL preview of a tiled bundle: the overview is the snapshot's model, drawn over the
// whole image by paintGL; here the tiles the view wants are asked of the snapshot's streamer
// (decoded on its worker thread), each delivered tile gets textures of its own (eigenimages,
// mean, and its coefficients for the current lights), and the visible ones are drawn with the
// relighting shader into their place over the overview. A tile's textures hold it with margins
// of its neighbours' pixels (DecodedTile), so the shader's deblocking runs across the seams as in
// the whole image; the quad shows the tile's own pixels of them. Only the visible tiles are relit:
// a light change combines and uploads the coefficients of those alone. Tile textures are kept under
// kTileTextureBytes, the least recently drawn evicted first.
#include "panels/preview/gl_preview.h"

#include <QTimer>

#include <algorithm>
#include <iterator>

namespace relume::ui {

TileStatus GlPreview::tileStatus() const {
    TileStatus s;
    s.tiled = streamer_ != nullptr;
    s.wanted = int(tilePlan_.tiles.size());
    s.shown = tilesShown_;
    s.seamed = tilesSeamed_;
    return s;
}

void GlPreview::resizeGL(int, int) {
    updateTilePlan();
}

void GlPreview::updateTilePlan() {
    const auto streamer = state_.snapshot ? state_.snapshot->tiled : nullptr;
    if (streamer != streamer_) {
        if (streamer_)
            streamer_->cancel();
        streamer_ = streamer;
        readyTiles_.clear();
        requestedTiles_.clear();
        tilesStale_ = !glTiles_.empty();
        tilesShown_ = 0;
        overviewFirst_ = streamer_ != nullptr;
    }
    tilePlan_ = {};
    if (!streamer_)
        return;
    // Relit and Raking (the panel puts the raking light in the state); the views that need the
    // normal map show the overview's.
    const bool tiledMode = state_.mode == PreviewMode::Relit || state_.mode == PreviewMode::Raking;
    tilePlan_ = planTiles(streamer_->index(), size(), devicePixelRatioF(), state_.view,
                          streamer_->tileBudget());
    if (!tiledMode)
        tilePlan_.tiles.clear();
    // Hold only the tiles the view shows (the streamer's cache keeps the others under its cap).
    keepShown(tilePlan_, readyTiles_);
    if (tilePlan_.tiles == requestedTiles_)
        return;
    requestedTiles_ = tilePlan_.tiles;
    // What the last frame drew was another plan's: nothing of this one is shown until the next.
    tilesShown_ = tilesSeamed_ = 0;
    std::weak_ptr<TileStreamer> source = streamer_;
    std::shared_ptr<Liveness> alive = alive_;
    // All the plan's tiles (those held come back at once, undecoded): a tile's margins are
    // its neighbours in the plan, a held tile comes again with a neighbour newly in view.
    streamer_->request(tilePlan_.tiles, [alive, source](const TilePtr& tile) {
        deliverTo(alive, [alive, source, tile] {
            auto* self = static_cast<GlPreview*>(alive->object);
            if (!self || self->streamer_ != source.lock() || !self->tilePlan_.shows(tile->index))
                return;
            TilePtr& held = self->readyTiles_[tile->index];
            if (held == tile)
                return;
            held = tile;
            self->update();
        });
    });
}

void GlPreview::releaseTiles() {
    for (auto& [index, g] : glTiles_) {
        const GLuint tex[4] = {g.eigen, g.coeff, g.mean, g.lightCoeff};
        glDeleteTextures(4, tex);
    }
    glTiles_.clear();
    glTileBytes_ = 0;
    tilesStale_ = false;
}

bool GlPreview::uploadTile(const DecodedTile& tile, GlTile& g) {
    const relume::Model& m = *tile.model;
    const int pw = m.layout.paddedWidth, ph = m.layout.paddedHeight, comps = m.components();
    if (m.eigenRgb.size() < size_t(comps) * pw * ph * 3 || m.meanRgb.size() < size_t(pw) * ph * 3)
        return false;
    GLuint tex[4];
    glGenTextures(4, tex);
    g.eigen = tex[0];
    g.coeff = tex[1];
    g.mean = tex[2];
    g.lightCoeff = tex[3];
    for (GLuint t : {g.eigen, g.coeff, g.lightCoeff}) {
        glBindTexture(GL_TEXTURE_2D_ARRAY, t);
        glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    }
    const float none[4] = {0, 0, 0, 0};
    glBindTexture(GL_TEXTURE_2D_ARRAY, g.lightCoeff);
    glTexImage3D(GL_TEXTURE_2D_ARRAY, 0, GL_RGBA32F, 1, 1, 1, 0, GL_RGBA, GL_FLOAT, none);
    glBindTexture(GL_TEXTURE_2D, g.mean);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glBindTexture(GL_TEXTURE_2D_ARRAY, g.eigen);
    glTexImage3D(GL_TEXTURE_2D_ARRAY, 0, GL_RGB32F, pw, ph, std::max(1, comps), 0, GL_RGB, GL_FLOAT,
                 comps > 0 ? m.eigenRgb.data() : nullptr);
    glBindTexture(GL_TEXTURE_2D, g.mean);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB32F, pw, ph, 0, GL_RGB, GL_FLOAT, m.meanRgb.data());
    g.bytes = uint64_t(std::max(1, comps) + 1) * pw * ph * 3 * sizeof(float);
    g.coeffSerial = 0;
    g.tileSerial = tile.serial;
    if (glGetError() != GL_NO_ERROR) {
        glDeleteTextures(4, tex);
        g = GlTile{};
        return false;
    }
    return true;
}

void GlPreview::drawTiles(QSize vp, double dpr) {
    tilesShown_ = 0;
    tilesSeamed_ = 0;
    if (tilesStale_)
        releaseTiles();
    if (!streamer_ || tilePlan_.tiles.empty() || !error_.isEmpty())
        return;
    if (overviewFirst_) {
        // The first frame of a bundle is its overview: tiles (decoding meanwhile) from the next.
        overviewFirst_ = false;
        if (!readyTiles_.empty()) // else the first tile's arrival asks for the next frame
            QTimer::singleShot(0, this, [this] { update(); });
        return;
    }
    // The overview's textures and light uniforms, put back after the tiles.
    const GLuint ovEigen = texEigen_, ovCoeff = texCoeff_, ovMean = texMean_,
                 ovLight = texLightCoeff_;
    GlTile saved;
    std::copy_n(meanWeight_, 3, saved.meanWeight);
    saved.lightGroups = lightGroups_;
    std::copy_n(lightMean_, kMaxLights, saved.lightMean);
    for (int c = 0; c < 3; ++c)
        std::copy_n(lightRgb_[c], kMaxLights, saved.lightRgb[c]);
    auto loadUniforms = [this](const GlTile& g) {
        std::copy_n(g.meanWeight, 3, meanWeight_);
        lightGroups_ = g.lightGroups;
        std::copy_n(g.lightMean, kMaxLights, lightMean_);
        for (int c = 0; c < 3; ++c)
            std::copy_n(g.lightRgb[c], kMaxLights, lightRgb_[c]);
    };
    const relume::TiledIndex& index = streamer_->index();
    // A few uploads per frame: a burst of tiles does not hold the GUI thread up; the rest go
    // into the next frames (the overview shows there meanwhile).
    constexpr int kUploadsPerFrame = 4;
    int uploads = 0;
    bool more = false;
    for (int t : tilePlan_.tiles) {
        auto ready = readyTiles_.find(t);
        if (ready == readyTiles_.end())
            continue;
        const DecodedTile& tile = *ready->second;
        auto it = glTiles_.find(t);
        if (it != glTiles_.end() && it->second.tileSerial != tile.serial) {
            // Textures of the tile's older build (alone, now with its margins): replaced.
            const GLuint tex[4] = {it->second.eigen, it->second.coeff, it->second.mean,
                                   it->second.lightCoeff};
            glDeleteTextures(4, tex);
            glTileBytes_ -= it->second.bytes;
            glTiles_.erase(it);
            it = glTiles_.end();
        }
        if (it == glTiles_.end() && uploads >= kUploadsPerFrame) {
            more = true;
            continue;
        }
        if (it == glTiles_.end()) {
            ++uploads;
            // Room for it: the least recently drawn tiles that the view does not show go.
            GlTile g;
            const relume::Model& m = *tile.model;
            const uint64_t need = uint64_t(std::max(1, m.components()) + 1) * m.layout.paddedWidth *
                                  m.layout.paddedHeight * 3 * sizeof(float);
            while (glTileBytes_ + need > kTileTextureBytes) {
                auto lru = glTiles_.end();
                for (auto j = glTiles_.begin(); j != glTiles_.end(); ++j)
                    if (!tilePlan_.shows(j->first) &&
                        (lru == glTiles_.end() || j->second.used < lru->second.used))
                        lru = j;
                if (lru == glTiles_.end())
                    break;
                const GLuint tex[4] = {lru->second.eigen, lru->second.coeff, lru->second.mean,
                                       lru->second.lightCoeff};
                glDeleteTextures(4, tex);
                glTileBytes_ -= lru->second.bytes;
                glTiles_.erase(lru);
            }
            if (!uploadTile(tile, g))
                continue;
            glTileBytes_ += g.bytes;
            it = glTiles_.emplace(t, g).first;
        }
        GlTile& g = it->second;
        g.used = ++tileClock_;
        texEigen_ = g.eigen;
        texMean_ = g.mean;
        texCoeff_ = g.coeff;
        texLightCoeff_ = g.lightCoeff;
        if (g.coeffSerial != stateSerial_) {
            // This tile's coefficients for the current lights (combine: its blocks only).
            uploadCoefficientsFor(*tile.engine, *tile.model);
            std::copy_n(meanWeight_, 3, g.meanWeight);
            g.lightGroups = lightGroups_;
            std::copy_n(lightMean_, kMaxLights, g.lightMean);
            for (int c = 0; c < 3; ++c)
                std::copy_n(lightRgb_[c], kMaxLights, g.lightRgb[c]);
            g.coeffSerial = stateSerial_;
        } else {
            loadUniforms(g);
        }
        bindRelight(*tile.model);
        setDisplayUniforms(*tile.model, false);
        // The tile's own pixels of the model (the margins around them are read by the filter
        // at the seams only).
        const relume::BlockLayout& L = tile.model->layout;
        const QRectF uv(double(tile.margins.left) / L.width, double(tile.margins.top) / L.height,
                        double(tile.width) / L.width, double(tile.height) / L.height);
        const QRectF r = tileRect(index, tilePlan_, t);
        drawQuad(QRectF(r.topLeft() * dpr, r.size() * dpr), vp, 0, uv);
        ++tilesShown_;
        tilesSeamed_ += seamed(tile, index, tilePlan_.tiles);
    }
    texEigen_ = ovEigen;
    texCoeff_ = ovCoeff;
    texMean_ = ovMean;
    texLightCoeff_ = ovLight;
    loadUniforms(saved);
    if (more)
        update();
}

} // namespace relume::ui
