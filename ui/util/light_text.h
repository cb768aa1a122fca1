// Light colours and lights as text (the --lights option, the Lights table's colour cell). A
// colour is explicit about its scale: "R,G,B" in 0–1, "R,G,B/255" in 0–255, or "#rrggbb";
// "255,0,0" (0–255 without saying so) is rejected with a message rather than taken as a
// colour 255 times too bright.
#pragma once

#include "relume/relight.h"

#include <QString>

#include <Eigen/Core>

namespace relume::ui {

bool parseLightColour(const QString& text, Eigen::Vector3d& out, QString& error);
// X,Y,Z[,INTENSITY[,COLOUR]]: the direction is normalised; COLOUR as parseLightColour (three
// numbers, the last one may end in /255, or #rrggbb).
bool parseStudioLight(const QString& text, relume::Light& out, QString& error);

} // namespace relume::ui
