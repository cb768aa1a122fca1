// The application icon, painted (the SVG in resources/icons is for desktop integration; Qt's
// SVG plugin may be missing at run time).
#pragma once

#include <QIcon>

namespace relume::ui {

QIcon appIcon();

} // namespace relume::ui
