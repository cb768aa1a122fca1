// Can this process make an OpenGL 3.3 core context? Asked before any QOpenGLWidget is created:
// on the offscreen platform (and some remote displays) a QOpenGLWidget fails or crashes.
#pragma once

#include <QString>

namespace relume::ui {

struct GlProbe {
    bool ok = false;
    QString reason;   // why not, when !ok
    QString renderer; // GL_RENDERER and version, when ok
    int maxTextureSize = 0;
    int maxArrayLayers = 0;
};

// The surface format the preview asks for (3.3 core). Set it as the default before the
// QApplication is created.
void setDefaultGlFormat();
// Probed once per process (needs a QGuiApplication); RELUME_NO_GL=1 forces "not available".
const GlProbe& probeOpenGL();

} // namespace relume::ui
