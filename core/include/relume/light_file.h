// Reading and writing light files: .lp (as RTI light domes write them) and Relight's JSON files.
//
// .lp: line 1: N (optional: a file whose first line is already an image line is read without
//      it); then N lines: imagefile x y z   (x right, y up, z toward the camera; paths relative
//      to the .lp file; blank lines and lines starting with # skip; LF, CRLF or CR line ends).
//  - A file name holding spaces is written in double quotes ("my image.png 0 0 1"); names may not
//    contain a double quote. An unquoted name with spaces (as Relight writes them) is accepted
//    when that file exists.
//  - Numbers may use a decimal comma (0,25). Vectors need not be unit length: they are
//    normalised, with a warning when one is more than 5% off.
//  - Windows separators (\) are read as /. A name that does not exist as written while its last
//    path component does beside the .lp (a dome's absolute Windows path, C:\caps\img01.jpg)
//    resolves to that file beside the .lp, with a warning that says so.
// Relight (cnr-isti-vclab/relight): a .dome file (JSON: "directions": [{"x":..,"y":..,"z":..}],
// also "positionsSphere"/"positions3d", "lightConfiguration") pairs its directions, in order,
// with the images of its folder sorted by name (JPEG first, as Relight does, else every image);
// a .relight project (JSON: "folder", "images": [{"filename", "skip", "visible"}], "dome") with
// the images it lists. A .json file is read as either.
#pragma once

#include "relume/status.h"

#include <Eigen/Core>
#include <string>
#include <vector>

namespace relume {

struct LightEntry {
    std::string file;    // as written in the light file (for a .dome: the image's file name)
    std::string path;    // resolved against the light file's folder
    Eigen::Vector3d dir; // normalised
    int line = 0;        // 1-based line number in the light file
    double length = 1.0; // the vector's length as written (before normalising)
};

// INPUT is a light file or a folder holding exactly one .lp (or, when it holds no .lp, exactly
// one .dome or .relight file). Errors name the file and line: missing or non-numeric N, N that
// disagrees with the lines, a short line, a zero vector, a duplicate image entry, a duplicate
// direction, malformed JSON, a .dome whose direction count differs from its folder's images.
Result<std::string> findLightFile(const std::string& input);
Result<std::vector<LightEntry>> parseLightFile(const std::string& lightPath);
// The same, and appends to *warnings (when given) one line per thing read otherwise than as
// written: vectors normalised that were more than 5% off unit length, image paths that did not
// exist and were found beside the light file, light positions read as directions.
Result<std::vector<LightEntry>> parseLightFile(const std::string& lightPath,
                                               std::vector<std::string>* warnings);

// Writes a .lp atomically. Files are written as given (relative names expected).
Status writeLightFile(const std::string& lpPath, const std::vector<std::string>& files,
                      const std::vector<Eigen::Vector3d>& dirs);

} // namespace relume
