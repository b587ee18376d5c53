// libFuzzer target: VDB loading and a tiny render on arbitrary bytes.
//
// The bytes are written to a .vdb file and go the way `vdb_photon render FILE.vdb` takes them:
// readGridInfo and printVdbInfo (the `info` command), then quickLookScene (the bare-.vdb scene:
// density and emission grids by name) and Scene::load through readScalarGrid, then a 4x4-pixel
// photon-mapped render with 64 photons and 1 sample per pixel. The read sandbox is on, as in
// the product, with low limits so that a file that makes OpenVDB allocate without bound costs a
// second, not a minute.
//
// The contract under test: every input is read into sound grids (and renders to finite pixels)
// or throws vdbp::Error(kExitBadInput) with one line naming the file; anything else (another
// exception, a crash, a hang, a sanitizer report in this process, a NaN pixel) is a bug. A crash
// inside the sandbox child is not: it is the sandbox doing its job, and it ends in an Error.
// Run: `make fuzz` (see docs/robustness.md).
#include "core/error.h"
#include "film/image.h"
#include "io/grid_summary.h"
#include "io/vdb_reader.h"
#include "scene/quicklook.h"
#include "scene/scene.h"
#include "support/test_scenes.h"

#include <tbb/global_control.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <string>

namespace {

const std::string &scratchPath() {
    static const std::string path = [] {
        char tmpl[] = "/tmp/vdbp_fuzz_vdb_XXXXXX.vdb";
        const int fd = ::mkstemps(tmpl, 4);
        if (fd < 0) std::abort();
        ::close(fd);
        return std::string(tmpl);
    }();
    return path;
}

[[noreturn]] void fail(const char *what, const std::string &detail) {
    std::fprintf(stderr, "fuzz_vdb: %s: %s\n", what, detail.c_str());
    std::abort();
}

void checkError(const vdbp::Error &e, const std::string &path) {
    const std::string msg = e.what();
    if (e.code() != vdbp::kExitBadInput) fail("wrong exit code", msg);
    if (msg.find('\n') != std::string::npos) fail("message is not one line", msg);
    if (msg.size() >= 400) fail("message longer than 400 characters", msg.substr(0, 400));
    if (msg.rfind(path, 0) != 0) fail("message does not name the file", msg);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int *, char ***) {
    vdbp::VdbReadPolicy policy;
    policy.sandbox = true;
    policy.memoryBytes = uint64_t(768) << 20;
    policy.seconds = 10;
    vdbp::setVdbReadPolicy(policy);
    vdbp::initializeOpenVdb();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    // One thread: libFuzzer runs one input at a time, and the machine has few cores.
    static tbb::global_control oneThread(tbb::global_control::max_allowed_parallelism, 1);
    const std::string &path = scratchPath();
    FILE *f = std::fopen(path.c_str(), "wb");
    if (!f) std::abort();
    std::fwrite(data, 1, size, f);
    std::fclose(f);

    try {
        // Step 1: `vdb_photon info`.
        std::ostringstream table;
        vdbp::printVdbInfo(path, table);

        // Step 2: the quick-look scene, loaded and rendered at 4x4.
        // Every grid is rendered, however dense: free flights give up after a bounded number of
        // tentative collisions (media/free_flight.h), so one voxel of 1e32 no longer hangs it.
        vdbp::SceneDesc desc = vdbp::quickLookScene(path, 'y', 4, 4);
        desc.render.photons = 64;
        desc.render.spp = 1;
        desc.render.threads = 1;
        const vdbp::test::TestRenderer renderer(desc);
        const vdbp::Image img = renderer.render();
        for (float v : img.rgba)
            if (!std::isfinite(v)) fail("non-finite pixel", path);
        for (const auto &layer : img.aovs)
            for (float v : layer.second)
                if (!std::isfinite(v)) fail("non-finite AOV value", layer.first);
    } catch (const vdbp::Error &e) {
        checkError(e, path);
    } catch (const std::exception &e) {
        fail("exception other than vdbp::Error", e.what());
    }
    return 0;
}
