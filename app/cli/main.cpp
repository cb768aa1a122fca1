// relume-cli: the batch front end over the Relume core.
#include "commands.h"

#include <cstdio>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <cstring>
#include <string>
#include <vector>

int main(int argc, char** argv) {
    using namespace relume::cli;
#ifdef __GLIBC__
    // The encoder's per-block work arrays (up to a few MB each, thousands of them) come from the
    // heap and stay there between blocks: glibc would map and unmap each one (the first touch of
    // every fresh page is costly on virtual machines), until its threshold adapts.
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 64 << 20);
#endif
    if (argc < 2) {
        printUsage(stderr);
        return 2;
    }
    const std::string cmd = argv[1];
    std::vector<std::string> rest(argv + 2, argv + argc);
    if (cmd == "--help" || cmd == "-h" || cmd == "help") {
        printUsage(stdout);
        return 0;
    }
    if (cmd == "--version") {
        std::printf("relume-cli %s\n", RELUME_VERSION);
        return 0;
    }
    if (cmd == "sample")
        return cmdSample(rest);
    if (cmd == "encode")
        return cmdEncode(rest);
    if (cmd == "decode")
        return cmdDecode(rest);
    if (cmd == "relight")
        return cmdRelight(rest);
    if (cmd == "info")
        return cmdInfo(rest);
    if (cmd == "eval")
        return cmdEval(rest);
    if (cmd == "bench")
        return cmdBench(rest);
    if (cmd == "export")
        return cmdExport(rest);
    if (cmd == "lights")
        return cmdLights(rest);
    std::fprintf(stderr, "relume-cli: unknown command '%s' (see relume-cli --help)\n", cmd.c_str());
    return 2;
}
