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

// `relume --bench-open BUNDLE`: bundle load to first relit frame in the studio. A 1366x768
// window opens the bundle `runs` times (as File > Open does) and times each open from the call
// to the first frame on screen (the preview up to date: a tiled bundle's overview); prints
//   open bundle=... renderer="..." image=WxH shown=WxH first_ms=F best_ms=B decode_ms=D runs=N
// Returns 0, or 1 when the bundle does not open.
int runOpenBenchmark(const QString& bundle, int runs);

} // namespace relume::studio
