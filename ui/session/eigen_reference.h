// The eigenimages before quantisation, for the before/after comparison of the inspector: the
// core's own block PCA (relume::computePcaReference, the encoder's first stage, parallel over
// blocks), scaled as the profile's model holds them (paper: sqrt(S) V^T; rd: unit eigenvectors).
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
