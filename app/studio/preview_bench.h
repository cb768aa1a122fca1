// `relume --bench-preview BUNDLE`: the OpenGL preview's frame rate, for `relume-cli bench`.
#pragma once

#include <QList>
#include <QString>

namespace relume::studio {

// Opens the bundle (or "synthetic:SIZE", the model relume-cli bench uses), draws `frames` frames
// per light count into an offscreen framebuffer at the model's size and prints one line per count:
//   preview gl renderer="..." size=WxH components=K lights=N frames=F seconds=S fps=R
// Returns 0, or 1 (unreadable bundle) / 3 (no OpenGL: one line "preview unavailable: ...").
int runPreviewBenchmark(const QString& bundle, const QList<int>& lightCounts, int frames);

} // namespace relume::studio
