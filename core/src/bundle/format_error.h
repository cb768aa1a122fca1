// The bundle readers' error for a corrupt, truncated or unknown bundle (or stream within it).
#pragma once

#include "relume/status.h"

#include <string>
#include <utility>

namespace relume {

inline Status formatError(std::string message) {
    return Status::error(ErrorCode::FormatError, std::move(message));
}

} // namespace relume
