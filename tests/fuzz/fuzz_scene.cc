// libFuzzer target: the scene file reader on arbitrary bytes.
//
// The bytes are written to a file and read with loadSceneFile, as `vdb_photon render` does:
// JSON parsing (errors with line and column), then parseScene's typed reads and range checks.
// Nothing here opens a VDB. The contract under test: every input either yields a SceneDesc or
// throws vdbp::Error(kExitBadInput) with one line naming the scene file; anything else (another
// exception, a crash, a sanitizer report) is a bug. Run: `make fuzz` (see docs/robustness.md).
#include "core/error.h"
#include "scene/scene_loader.h"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

/// One scratch file per fuzzing process, rewritten for every input.
const std::string &scratchPath() {
    static const std::string path = [] {
        char tmpl[] = "/tmp/vdbp_fuzz_scene_XXXXXX.json";
        const int fd = ::mkstemps(tmpl, 5);
        if (fd < 0) std::abort();
        ::close(fd);
        return std::string(tmpl);
    }();
    return path;
}

[[noreturn]] void fail(const char *what, const std::string &detail) {
    std::fprintf(stderr, "fuzz_scene: %s: %s\n", what, detail.c_str());
    std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    const std::string &path = scratchPath();
    FILE *f = std::fopen(path.c_str(), "wb");
    if (!f) std::abort();
    std::fwrite(data, 1, size, f);
    std::fclose(f);

    try {
        vdbp::loadSceneFile(path, /*frame=*/7, {});
    } catch (const vdbp::Error &e) {
        const std::string msg = e.what();
        if (e.code() != vdbp::kExitBadInput) fail("wrong exit code", msg);
        if (msg.find('\n') != std::string::npos) fail("message is not one line", msg);
        if (msg.rfind(path, 0) != 0) fail("message does not name the scene file", msg);
    } catch (const std::exception &e) {
        fail("exception other than vdbp::Error", e.what());
    }
    return 0;
}
