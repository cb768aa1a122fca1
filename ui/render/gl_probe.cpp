#include "render/gl_probe.h"

#include <QGuiApplication>
#include <QOffscreenSurface>
#include <QOpenGLContext>
#include <QOpenGLFunctions>
#include <QSurfaceFormat>

namespace relume::ui {

void setDefaultGlFormat() {
    QSurfaceFormat f;
    f.setVersion(3, 3);
    f.setProfile(QSurfaceFormat::CoreProfile);
    f.setDepthBufferSize(0);
    f.setStencilBufferSize(0);
    QSurfaceFormat::setDefaultFormat(f);
}

static GlProbe runProbe() {
    GlProbe r;
    if (qEnvironmentVariableIntValue("RELUME_NO_GL") != 0) {
        r.reason = QStringLiteral("disabled by RELUME_NO_GL");
        return r;
    }
    if (!QGuiApplication::instance()) {
        r.reason = QStringLiteral("no application object");
        return r;
    }
    const QString platform = QGuiApplication::platformName();
    if (platform == QLatin1String("offscreen") || platform == QLatin1String("minimal") ||
        platform == QLatin1String("vnc")) {
        r.reason = QStringLiteral("the '%1' platform has no OpenGL").arg(platform);
        return r;
    }
    QOpenGLContext ctx;
    ctx.setFormat(QSurfaceFormat::defaultFormat());
    if (!ctx.create()) {
        r.reason = QStringLiteral("no OpenGL context could be created");
        return r;
    }
    const QSurfaceFormat got = ctx.format();
    if (got.version() < qMakePair(3, 3)) {
        r.reason = QStringLiteral("OpenGL %1.%2 found, 3.3 needed")
                       .arg(got.majorVersion())
                       .arg(got.minorVersion());
        return r;
    }
    QOffscreenSurface surface;
    surface.setFormat(got);
    surface.create();
    if (!surface.isValid() || !ctx.makeCurrent(&surface)) {
        r.reason = QStringLiteral("the OpenGL context could not be made current");
        return r;
    }
    QOpenGLFunctions* f = ctx.functions();
    r.renderer =
        QStringLiteral("%1, OpenGL %2.%3")
            .arg(QString::fromLatin1(reinterpret_cast<const char*>(f->glGetString(GL_RENDERER))))
            .arg(got.majorVersion())
            .arg(got.minorVersion());
    r.software = isSoftwareRenderer(
        QString::fromLatin1(reinterpret_cast<const char*>(f->glGetString(GL_RENDERER))));
    f->glGetIntegerv(GL_MAX_TEXTURE_SIZE, &r.maxTextureSize);
    f->glGetIntegerv(0x88FF /* GL_MAX_ARRAY_TEXTURE_LAYERS */, &r.maxArrayLayers);
    ctx.doneCurrent();
    r.ok = true;
    return r;
}

bool isSoftwareRenderer(const QString& renderer) {
    for (const char* name : {"llvmpipe", "softpipe", "swrast", "software rasterizer", "swiftshader",
                             "microsoft basic render"})
        if (renderer.contains(QLatin1String(name), Qt::CaseInsensitive))
            return true;
    return false;
}

PreviewChoice previewChoice() {
    const QString v = qEnvironmentVariable("RELUME_PREVIEW").trimmed().toLower();
    if (v == QLatin1String("gl") || v == QLatin1String("opengl"))
        return PreviewChoice::Gl;
    if (v == QLatin1String("cpu"))
        return PreviewChoice::Cpu;
    return PreviewChoice::Auto;
}

bool previewUsesGl(const GlProbe& probe, PreviewChoice choice, QString* why) {
    QString reason;
    bool gl = false;
    if (!probe.ok)
        reason = QStringLiteral("OpenGL is not available (%1)").arg(probe.reason);
    else if (choice == PreviewChoice::Cpu)
        reason = QStringLiteral("RELUME_PREVIEW=cpu");
    else if (choice == PreviewChoice::Auto && probe.software)
        reason = QStringLiteral("OpenGL draws in software here (%1), slower than the CPU engine "
                                "(RELUME_PREVIEW=gl to use it anyway)")
                     .arg(probe.renderer);
    else
        gl = true;
    if (why)
        *why = reason;
    return gl;
}

const GlProbe& probeOpenGL() {
    static const GlProbe probe = runProbe();
    return probe;
}

} // namespace relume::ui
