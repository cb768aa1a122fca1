// The relume-cli commands. Each returns the process exit code: 0 success, 1 bad input or
// failure (one line on stderr), 2 usage error.
#pragma once

#include "relume/progress.h"

#include <cstdio>
#include <string>
#include <vector>

namespace relume::cli {

int cmdSample(const std::vector<std::string>& args);
int cmdEncode(const std::vector<std::string>& args);
int cmdDecode(const std::vector<std::string>& args);
int cmdRelight(const std::vector<std::string>& args);
int cmdInfo(const std::vector<std::string>& args);
int cmdEval(const std::vector<std::string>& args);
// eval INPUT --holdout N: the held-out evaluation (app/cli/cmd_eval_holdout.cpp).
int cmdEvalHoldout(const std::vector<std::string>& args);
int cmdBench(const std::vector<std::string>& args);  // app/cli/bench.cpp
int cmdExport(const std::vector<std::string>& args); // app/cli/cmd_export.cpp
int cmdLights(const std::vector<std::string>& args); // app/cli/cmd_lights.cpp

void printUsage(std::FILE* to);
// Progress on stderr, only when it is a terminal (app/cli/commands.cpp).
ProgressFn terminalProgress();

} // namespace relume::cli
