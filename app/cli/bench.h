// relume-cli bench: the method's experiments on the sample scene (or a given data set), the
// peers side by side at matched PSNR, error against run time, and the performance goals.
#pragma once

#include <string>
#include <vector>

namespace relume::cli {

int cmdBench(const std::vector<std::string>& args);

} // namespace relume::cli
