// libFuzzer target: the .lp light-file parser. The input is written to a file (the parser reads
// a path); a file that parses is written back with writeLightFile and must read back the same.
#include "relume/light_file.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <unistd.h>

using namespace relume;

namespace {

std::string dir; // created on first use, removed at exit

void removeScratch() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
}

const std::string& scratchDir() {
    if (dir.empty()) {
        const char* base = std::getenv("TMPDIR");
        std::string tmpl = std::string(base && *base ? base : "/tmp") + "/relume-fuzz-lp-XXXXXX";
        if (!::mkdtemp(tmpl.data()))
            std::abort();
        dir = tmpl;
        std::atexit(removeScratch);
    }
    return dir;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string path = scratchDir() + "/in.lp";
    if (FILE* f = std::fopen(path.c_str(), "wb")) {
        if (size)
            std::fwrite(data, 1, size, f);
        std::fclose(f);
    } else {
        std::abort();
    }
    auto entries = parseLightFile(path);
    if (!entries)
        return 0;
    std::vector<std::string> files;
    std::vector<Eigen::Vector3d> dirs;
    for (const auto& e : *entries) {
        if (!(e.dir.allFinite() && std::abs(e.dir.norm() - 1.0) < 1e-9))
            __builtin_trap(); // directions come back normalised
        files.push_back(e.file);
        dirs.push_back(e.dir);
    }
    const std::string back = scratchDir() + "/back.lp";
    if (!writeLightFile(back, files, dirs).isOk())
        return 0; // names the writer cannot represent (e.g. holding a double quote)
    auto again = parseLightFile(back);
    if (!again || again->size() != entries->size())
        __builtin_trap(); // what the writer writes, the parser reads
    for (size_t i = 0; i < files.size(); ++i)
        if ((*again)[i].file != files[i] || ((*again)[i].dir - dirs[i]).norm() > 1e-12)
            __builtin_trap();
    return 0;
}
