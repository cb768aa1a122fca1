// Can this process make an OpenGL 3.3 core context? Asked before any QOpenGLWidget is created:
// on the offscreen platform (and some remote displays) a QOpenGLWidget fails or crashes.
#pragma once

#include <QString>

namespace relume::ui {

struct GlProbe {
    bool ok = false;
    QString reason;   // why not, when !ok
    QString renderer; // GL_RENDERER and version, when ok
    // The renderer draws on the CPU (Mesa llvmpipe, softpipe or swrast, SwiftShader, Microsoft's
    // basic renderer): each frame of the preview's shader then costs hundreds of milliseconds,
    // where the CPU relighting engine takes a few.
    bool software = false;
    int maxTextureSize = 0;
    int maxArrayLayers = 0;
};

// Whether a GL_RENDERER string names a software rasteriser.
bool isSoftwareRenderer(const QString& renderer);

// Which preview the studio shows: RELUME_PREVIEW=gl or cpu, else automatic (OpenGL when a
// context can be made on a hardware renderer, the CPU engine otherwise).
enum class PreviewChoice { Auto, Gl, Cpu };
PreviewChoice previewChoice();
// Whether the preview uses OpenGL for this probe and choice; `why` says why not.
bool previewUsesGl(const GlProbe& probe, PreviewChoice choice, QString* why);

// The surface format the preview asks for (3.3 core). Set it as the default before the
// QApplication is created.
void setDefaultGlFormat();
// Probed once per process (needs a QGuiApplication); RELUME_NO_GL=1 forces "not available".
const GlProbe& probeOpenGL();

} // namespace relume::ui
