// Reading and writing .lp light files (as RTI light domes write them).
//   line 1: N
//   then N lines: imagefile x y z      (x right, y up, z toward the camera; paths relative to
//                                       the .lp file; blank lines and lines starting with # skip)
// A file name holding spaces must be written in double quotes ("my image.png 0 0 1"); names may
// not contain a double quote. Windows separators (\) are read as /. A name that does not exist
// beside the .lp while its last path component does (a dome's absolute Windows path) resolves to
// that component in the .lp's folder.
#pragma once

#include "relume/status.h"

#include <Eigen/Core>
#include <string>
#include <vector>

namespace relume {

struct LightEntry {
    std::string file;    // as written in the .lp
    std::string path;    // resolved against the .lp's folder
    Eigen::Vector3d dir; // normalised
    int line = 0;        // 1-based line number in the .lp
};

// INPUT is a .lp file or a folder holding exactly one .lp. Errors name the file and line:
// missing or non-numeric N, N that disagrees with the lines, a short line, a zero vector, a
// duplicate image entry, a duplicate direction.
Result<std::string> findLightFile(const std::string& input);
Result<std::vector<LightEntry>> parseLightFile(const std::string& lpPath);

// Writes atomically. Files are written as given (relative names expected).
Status writeLightFile(const std::string& lpPath, const std::vector<std::string>& files,
                      const std::vector<Eigen::Vector3d>& dirs);

} // namespace relume
