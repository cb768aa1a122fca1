// The eigenimages before quantisation, for the before/after comparison of the inspector. The
// core's encoder does not return them, so they are recomputed here with the core's own PCA over
// the same block matrices (mean removed, Y Cr Cb of a block in one vector when mixed), in the
// coded domain of the settings (rd: the source's stored values or log; paper: linear) and
// scaled as the profile's model holds them (paper: sqrt(S) V^T; rd: unit eigenvectors).
#pragma once

#include "session/session_types.h"

#include "relume/dataset.h"
#include "relume/progress.h"
#include "relume/status.h"

namespace relume::ui {

// Worker thread only (seconds on a large stack); honours cancellation through progress.
relume::Result<EigenReference> computeEigenReference(const relume::DataSet& data,
                                                     const relume::EncodeSettings& settings,
                                                     const relume::ProgressFn& progress = {});

} // namespace relume::ui
