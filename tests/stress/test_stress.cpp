// Stress cases: none may crash, hang, or produce NaN/Inf. Each case is tiny (a few
// pixels, a few thousand photons) and runs through both integrators where that makes sense;
// docs/robustness.md ("Stress cases") lists what each yields.
//
// "Finite" is checked twice: on the image (the render loop would hide a NaN by writing 0, so
// this only proves the file is sound) and on every raw camera sample (RadianceSample straight
// from Integrator::Li, which is where a NaN would show).
//
// Hangs are checked by the tests finishing at all: the dense, albedo-1 cases would take hours
// without the bounds of media/free_flight.h (a flight gives up after 65536 tentative collisions)
// and photons/photon_tracer.cpp (max_bounces, the memory budget, cancellation).
#include "core/cancel.h"
#include "core/error.h"
#include "core/memory.h"
#include "integrators/renderer.h"
#include "io/read_sandbox.h"
#include "io/vdb_reader.h"
#include "photons/photon_tracer.h"
#include "render/render_job.h"
#include "scene/quicklook.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <thread>

namespace fs = std::filesystem;
using namespace vdbp;
using namespace vdbp::test;

namespace {

constexpr int kN = 8;  ///< voxels along the cube's edge
constexpr int kRes = 6;

using Integ = RenderSettings::Integrator;

const char *name(Integ i) { return i == Integ::Path ? "path" : "photon"; }

/// A cube of kN³ voxels of `value` (edge `size` world units, centred on the origin) in `dir`,
/// a camera in front of it, a directional key light and a dim environment; sigma_a 0.5,
/// sigma_s 4 per unit density, and a density scale that gives optical depth ~4.5 across.
SceneDesc cubeScene(const TempDir &dir, double size = 1.0, float value = 1.0f) {
    const std::string vdb = dir.file("cube.vdb");
    if (!fs::exists(vdb)) writeVdb(vdb, {makeCubeGrid("density", kN, size / kN, value)});
    SceneDesc d;
    d.camera = camera(Vec3(0.3 * size, 0.2 * size, 3 * size), Vec3(0, 0, 0), 30, kRes, kRes);
    VolumeDesc v = volumeDesc(vdb, RGB(0.5), RGB(4.0), 0.3);
    v.densityScale = 1.0 / size;
    d.volumes.push_back(v);
    d.lights.push_back(directionalLight(Vec3(-1, -1, -0.5), RGB(2.0)));
    d.lights.push_back(environmentLight(RGB(0.1)));
    d.render.photons = 1310;  // stored: what 2000 emitted stored
    d.render.spp = 2;
    d.render.gatherK = 16;
    return d;
}

/// Every raw camera sample of `r` (one per pixel) is finite in all its parts.
void expectRawSamplesFinite(const TestRenderer &r, const std::string &what) {
    const Camera &cam = r.scene().camera();
    ThreadState ts = r.integrator().makeThreadState();
    int bad = 0;
    for (int y = 0; y < cam.height(); ++y)
        for (int x = 0; x < cam.width(); ++x) {
            Rng rng(7, uint64_t(y) * cam.width() + x);
            const RadianceSample s = r.integrator().Li(cam.generateRay(x + 0.5, y + 0.5), rng, ts);
            const bool ok = s.L.isFinite() && s.direct.isFinite() && s.indirect.isFinite() &&
                            s.emission.isFinite() && s.background.isFinite() &&
                            s.transmittance.isFinite() && std::isfinite(s.alpha) &&
                            !std::isnan(s.depth);
            bad += !ok;
        }
    EXPECT_EQ(bad, 0) << what << ": non-finite camera samples";
}

void expectImageFinite(const Image &img, const std::string &what) {
    int bad = 0;
    for (float v : img.rgba) bad += !std::isfinite(v);
    for (const auto &layer : img.aovs)
        for (float v : layer.second) bad += !std::isfinite(v);
    EXPECT_EQ(bad, 0) << what << ": non-finite pixel values";
}

/// Loads `desc`, renders it with each integrator asked for, checks raw samples and images;
/// returns the images (photon first, when asked).
std::vector<Image> renderChecked(const SceneDesc &desc, const std::string &what,
                                 std::vector<Integ> integrators = {Integ::Photon, Integ::Path}) {
    std::vector<Image> images;
    for (Integ i : integrators) {
        const std::string label = what + " [" + name(i) + "]";
        try {
            const auto start = std::chrono::steady_clock::now();
            const TestRenderer r(withIntegrator(desc, i));
            expectRawSamplesFinite(r, label);
            images.push_back(r.render());
            const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            std::cout << label << ": mean " << imageStats(images.back()).mean << ", " << s << " s\n";
            EXPECT_EQ(images.back().width, desc.camera.width) << label;
            expectImageFinite(images.back(), label);
        } catch (const Error &e) {
            ADD_FAILURE() << label << ": " << e.what();
            images.emplace_back();
        }
    }
    return images;
}

double imageMax(const Image &img) {
    double m = 0;
    for (size_t i = 0; i < img.rgba.size(); ++i)
        if (i % 4 != 3) m = std::max(m, double(img.rgba[i]));
    return m;
}

/// Sets the memory limit for one test and restores "the machine's memory" after it.
struct MemoryLimitScope {
    explicit MemoryLimitScope(uint64_t bytes) { setMemoryLimit(bytes); }
    ~MemoryLimitScope() { setMemoryLimit(0); }
};

/// Clears a cancellation request whatever the test did.
struct CancelScope {
    ~CancelScope() { cancelSignal().store(0); }
};

/// A cube of density 1e4 per unit (optical depth ~1e4 across) that scatters without absorbing,
/// lit by a point light at its centre: each photon scatters up to max_bounces times.
SceneDesc denseWhiteScene(const TempDir &dir) {
    SceneDesc d = cubeScene(dir);
    d.volumes[0].sigmaA = RGB(0.0);
    d.volumes[0].sigmaS = RGB(1.0);
    d.volumes[0].densityScale = 1e4;
    d.lights = {pointLight(Vec3(0, 0, 0), RGB(1.0))};
    return d;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Coefficients and geometry at the extremes
// ---------------------------------------------------------------------------------------------

TEST(Stress, DensityScaleFrom1em8To1e8) {
    TempDir dir;
    for (double scale : {1e-8, 1e-4, 1.0, 1e4, 1e8}) {
        SceneDesc d = cubeScene(dir);
        d.volumes[0].densityScale = scale;
        const std::vector<Image> img = renderChecked(d, "density scale " + std::to_string(scale));
        if (scale == 1e-8) {  // transparent: the environment shows through, 0.1 everywhere
            for (const Image &i : img) EXPECT_NEAR(imageStats(i).mean, 0.1, 1e-3);
        }
    }
}

TEST(Stress, VoxelSizeFrom1em4To1e4) {
    // The whole scene scales with the voxel (camera, cube) and the density with its inverse,
    // so every case is the same picture at another scale.
    for (double voxel : {1e-4, 1e-2, 1.0, 1e2, 1e4}) {
        TempDir dir;
        const std::vector<Image> img =
            renderChecked(cubeScene(dir, voxel * kN), "voxel size " + std::to_string(voxel));
        for (const Image &i : img) EXPECT_GT(imageMax(i), 0.0) << "voxel " << voxel;
    }
}

TEST(Stress, PhaseGNearPlusMinusOne) {
    TempDir dir;
    for (double g : {-0.999, 0.999}) {
        SceneDesc d = cubeScene(dir);
        d.volumes[0].phaseG = g;
        renderChecked(d, "g " + std::to_string(g));
    }
}

// ---------------------------------------------------------------------------------------------
// Grids: invalid values, empty, one voxel, one absurd voxel
// ---------------------------------------------------------------------------------------------

TEST(Stress, GridWithNanInfNegativeAndDenormalValues) {
    TempDir dir;
    const std::string vdb = dir.file("bad_values.vdb");
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    const float denormal = std::numeric_limits<float>::denorm_min() * 1000;
    ASSERT_EQ(std::fpclassify(denormal), FP_SUBNORMAL);
    const float pattern[6] = {nan, inf, -inf, -1.0f, denormal, 1.0f};
    auto grid = openvdb::FloatGrid::create(nan);  // an invalid background too
    grid->setName("density");
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    grid->setTransform(openvdb::math::Transform::createLinearTransform(1.0 / kN));
    auto acc = grid->getAccessor();
    int invalid = 0;
    for (int i = 0; i < kN; ++i)
        for (int j = 0; j < kN; ++j)
            for (int k = 0; k < kN; ++k) {
                const int p = (i + 2 * j + 3 * k) % 6;
                acc.setValueOn(openvdb::Coord(i, j, k), pattern[p]);
                invalid += p < 4;
            }
    // A grid of denormals only.
    auto tiny = openvdb::FloatGrid::create(0.0f);
    tiny->setName("denormal");
    tiny->setTransform(openvdb::math::Transform::createLinearTransform(1.0 / kN));
    for (int i = 0; i < kN; ++i) tiny->getAccessor().setValueOn(openvdb::Coord(i, i, i), denormal);
    writeVdb(vdb, {grid, tiny});

    const ScalarGrid read = readScalarGrid(vdb, "density", "");
    EXPECT_EQ(read.invalidValues, uint64_t(invalid) + 1) << "active voxels + the background";

    SceneDesc d = cubeScene(dir);
    d.volumes[0].file = d.volumes[0].fileKey = vdb;
    d.camera.lookAt = d.camera.position = Vec3(0.5, 0.5, 0.5);
    d.camera.position.z() += 3;
    renderChecked(d, "NaN/Inf/negative/denormal");
    for (double scale : {1.0, 1e8}) {
        d.volumes[0].densityGrid = "denormal";
        d.volumes[0].densityScale = scale;
        for (const Image &i : renderChecked(d, "denormals only, scale " + std::to_string(scale)))
            EXPECT_NEAR(imageStats(i).mean, 0.1, 1e-3) << "the environment shows through";
    }
}

TEST(Stress, EmptyGrid) {
    TempDir dir;
    const std::string vdb = dir.file("empty.vdb");
    auto empty = openvdb::FloatGrid::create(0.0f);
    empty->setName("density");
    writeVdb(vdb, {empty});
    SceneDesc d = cubeScene(dir);
    d.volumes[0].file = d.volumes[0].fileKey = vdb;
    for (const Image &i : renderChecked(d, "empty grid"))
        EXPECT_NEAR(imageStats(i).mean, 0.1, 1e-6) << "only the environment";

    // The quick look frames a unit cube at the origin (it used to put the camera on look_at).
    SceneDesc q = quickLookScene(vdb, 'y', kRes, kRes);
    EXPECT_GT((q.camera.position - q.camera.lookAt).length(), 0.5);
    EXPECT_EQ(q.camera.lookAt, Vec3(0, 0, 0));
    q.render.photons = 100;
    q.render.spp = 1;
    renderChecked(q, "quick look of an empty grid");
}

TEST(Stress, OneVoxelGrid) {
    TempDir dir;
    const std::string vdb = dir.file("one.vdb");
    auto one = openvdb::FloatGrid::create(0.0f);
    one->setName("density");
    one->setTransform(openvdb::math::Transform::createLinearTransform(0.1));
    one->getAccessor().setValueOn(openvdb::Coord(0, 0, 0), 1.0f);
    writeVdb(vdb, {one});
    SceneDesc d = cubeScene(dir);
    d.volumes[0].file = d.volumes[0].fileKey = vdb;
    d.volumes[0].densityScale = 10;
    d.camera = camera(Vec3(0, 0, 1), Vec3(0, 0, 0), 20, kRes, kRes);
    renderChecked(d, "one voxel");

    SceneDesc q = quickLookScene(vdb, 'y', kRes, kRes);
    q.render.photons = 160;  // stored: what 500 emitted stored
    q.render.spp = 1;
    renderChecked(q, "quick look of one voxel");
}

TEST(Stress, OneAbsurdVoxelEndsInBoundedTime) {
    // What fuzzing found: one voxel of 1e32 (a flipped exponent bit) in a thin grid made the
    // photon pass propose ~1e33 null collisions in its majorant cell. Flights through that
    // cell now give up (media/free_flight.h) and count as absorbed.
    TempDir dir;
    const std::string vdb = dir.file("spike.vdb");
    writeVdb(vdb, {makeCubeGrid("density", kN, 1.0 / kN, [](int i, int j, int k) {
                 return i == 2 && j == 3 && k == 4 ? 1e32f : 0.01f;
             })});
    SceneDesc d = cubeScene(dir);
    d.volumes[0].file = d.volumes[0].fileKey = vdb;
    d.render.photons = 63;  // nothing is stored: the cap emits 8 × 63, the 500 emitted before
    renderChecked(d, "one voxel of 1e32");
}

// ---------------------------------------------------------------------------------------------
// Photons: none, one, all at one point, a dense white medium
// ---------------------------------------------------------------------------------------------

TEST(Stress, ZeroAndOnePhotons) {
    TempDir dir;
    for (long long n : {0LL, 1LL}) {
        SceneDesc d = cubeScene(dir);
        d.render.photons = n;
        renderChecked(d, std::to_string(n) + " photons", {Integ::Photon});
    }
}

TEST(Stress, EveryPhotonAtOnePoint) {
    // The k nearest photons all at distance 0: the gather radius is 0, and the estimate must be
    // 0 rather than k/0.
    Photon p{};
    p.setDirection(Vec3(0, 0, 1));
    p.setFlux(RGB(1e-3));
    const PhotonMap map(std::vector<Photon>(500, p), Vec3(0, 0, 0));
    PhotonMap::Scratch scratch(16);
    PhaseMix phase;
    phase.add(0.3, 1.0);
    for (const Vec3 &x : {Vec3(0, 0, 0), Vec3(0.1, 0, 0), Vec3(1e6, 0, 0)}) {
        double r = -1;
        const RGB e = map.estimate(x, Vec3(0, 0, 1), phase, 16, 0.0, scratch, &r);
        EXPECT_TRUE(e.isFinite());
        if (x == Vec3(0, 0, 0)) {
            EXPECT_EQ(r, 0.0);
            EXPECT_TRUE(e.isBlack());
        }
    }

    // And a whole render with that map in place of the traced one.
    TempDir dir;
    const SceneDesc d = cubeScene(dir);
    std::unique_ptr<Scene> scene = Scene::load(d);
    const SceneView view{scene->media(), scene->lights(), &map, d.render};
    std::unique_ptr<Integrator> integrator = createIntegrator(view);
    RenderLoopStats stats;
    const Image img = renderImage(scene->camera(), *integrator, d.render, true, stats, nullptr);
    expectImageFinite(img, "every photon at one point");
    ThreadState ts = integrator->makeThreadState();
    Rng rng(1, 2);
    const RadianceSample s = integrator->Li(scene->camera().generateRay(3, 3), rng, ts);
    EXPECT_TRUE(s.L.isFinite() && s.indirect.isFinite());
}

TEST(Stress, DenseWhiteMediumIsBounded) {
    // Optical depth ~5000 from the centre to the surface, albedo 1: a photon's walk would take
    // ~τ² = 2.5e7 scatterings; max_bounces (1e5) ends it, and the pass stays finite.
    TempDir dir;
    SceneDesc d = denseWhiteScene(dir);
    // 8 photons asked: "auto" keeps ~8 a photon, and the floor (as many as asked) emits the 8
    // photons emitted before (~67 stored).
    d.render.photons = 8;
    renderChecked(d, "dense white medium, light inside");
    d.lights = {directionalLight(Vec3(-1, -1, -0.5), RGB(2.0))};
    d.render.photons = 1600;  // stored: what 200 emitted stored
    renderChecked(d, "dense white medium, light outside");
}

namespace {
/// Runs `d`'s photon pass with 32 MiB left in the budget; the one-line message of the refusal
/// (exit code 6), or "" when the pass was not refused.
std::string photonPassRefusal(const SceneDesc &d) {
    const MemoryLimitScope limit(residentMemoryBytes() + (uint64_t(32) << 20));
    try {
        const TestRenderer r(d);
    } catch (const Error &e) {
        const std::string msg = e.what();
        EXPECT_EQ(e.code(), kExitOutOfMemory) << msg;
        EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
        EXPECT_NE(msg.find("--max-memory"), std::string::npos) << msg;
        return msg;
    }
    return "";
}
}  // namespace

TEST(Stress, PhotonMapOutgrowingTheBudgetIsRefused) {
    // 2000 photons emitted of 1e5 scatterings each would store 2e8 photons (15 GiB): the pass
    // stops once the stored photons would need more than the memory left, with exit code 6.
    // (A count emitted with every collision stored runs no pilot: the stop in the pass itself,
    // what catches a pilot that underestimated.)
    TempDir dir;
    const SceneDesc d = denseWhiteScene(dir);
    const std::unique_ptr<Scene> scene = Scene::load(d);
    std::vector<const Light *> lights;
    for (const auto &l : scene->lights()) lights.push_back(l.get());
    PhotonTracer tracer(scene->media(), lights, scene->emitter(), d.render.maxBounces);
    tracer.setStoreProbability(1.0);
    const MemoryLimitScope limit(residentMemoryBytes() + (uint64_t(32) << 20));
    PhotonPassStats stats;
    try {
        tracer.trace(2000, 0, stats, nullptr);
        ADD_FAILURE() << "the pass was not stopped";
    } catch (const Error &e) {
        const std::string msg = e.what();
        EXPECT_EQ(e.code(), kExitOutOfMemory) << msg;
        EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
        EXPECT_NE(msg.find("photon pass: "), std::string::npos) << msg;
        EXPECT_NE(msg.find(" photons stored after "), std::string::npos) << msg;
        EXPECT_NE(msg.find("--max-memory"), std::string::npos) << msg;
    }
}

TEST(Stress, PhotonMapThePilotShowsOverTheBudgetIsRefusedBeforeThePass) {
    // With "auto" thinning the pilot measures ~1e5 collisions a photon and keeps ~8 of them: 8M
    // stored asked for would emit ~1M photons and need ~300 MiB, far over the 32 MiB left, so
    // the pass is refused before it traces a photon of its own (the render command's check
    // before pass 1 refuses the 8M directly; this is the pass's own).
    TempDir dir;
    SceneDesc d = denseWhiteScene(dir);
    d.render.photons = 8000000;
    const std::string msg = photonPassRefusal(d);
    EXPECT_NE(msg.find("photon pass: the pilot photons found "), std::string::npos) << msg;
    EXPECT_NE(msg.find(" photons would store about "), std::string::npos) << msg;
}

TEST(Stress, PhotonMapMemoryMatchesTheEstimate) {
    // PhotonTracer::kBytesPerStoredPhoton must not underestimate the peak of the pass and the
    // map built from it. Measured in a fresh process (this test alone, Release): 995000 stored
    // photons, peak growth 31.3–34.3 MiB = 33–36 bytes a photon from run to run, 0.83–0.91 of the
    // estimate (40 bytes; 37 of
    // 48 with 20-byte photons, 84 with 36-byte photons and FLANN's reordered copy). Since the
    // map is a forest built on two threads: 36.3–36.5 MiB, 0.96 of the estimate
    // (38.8 MiB, over it, before photon_map.cpp handed the sort's freed memory back). The
    // finished map holds 31.5 bytes a photon (PhotonMap::memoryBytes, checked below against
    // the 32 bytes a stored photon may take).
    // ASan's allocator adds redzones and keeps freed memory in quarantine (hundreds of MiB):
    // its peak says nothing about a Release build.
    if (builtWithAddressSanitizer()) GTEST_SKIP() << "memory use under AddressSanitizer is not representative";
    std::ofstream clear("/proc/self/clear_refs");
    if (!(clear << "5" << std::flush)) GTEST_SKIP() << "cannot reset the peak RSS";
    TempDir dir;
    SceneDesc d = denseWhiteScene(dir);
    d.render.photons = 995000;  // stored: what 5000 emitted stored
    d.render.maxBounces = 200;
    d.render.photonStoreProbability = 1.0;  // every collision stored ("auto" would keep ~8 a photon)
    std::unique_ptr<Scene> scene = Scene::load(d);
    const uint64_t before = residentMemoryBytes();
    std::ofstream("/proc/self/clear_refs") << "5";
    PhotonPassStats stats;
    const PhotonMap map(tracePhotons(*scene, d.render, stats, nullptr), scene->photonOrigin());
    const uint64_t peak = peakMemoryBytes() - before;
    const uint64_t estimate = PhotonTracer::memoryForPhotons(stats.stored);
    std::cout << "stored " << stats.stored << " photons: peak growth " << formatBytes(peak)
              << ", estimate " << formatBytes(estimate) << " (ratio " << double(peak) / estimate
              << ")\n";
    EXPECT_GT(stats.stored, 500000u);
    EXPECT_LE(peak, estimate + (uint64_t(2) << 20));
    const double mapBytesPerPhoton = double(map.memoryBytes()) / double(map.size());
    std::cout << "map: " << mapBytesPerPhoton << " bytes a stored photon\n";
    EXPECT_LE(mapBytesPerPhoton, 32.0);
}

// ---------------------------------------------------------------------------------------------
// Lights and camera in odd places
// ---------------------------------------------------------------------------------------------

TEST(Stress, LightInsideTheVolume) {
    TempDir dir;
    SceneDesc d = cubeScene(dir);
    d.lights = {pointLight(Vec3(0, 0, 0), RGB(1.0)),
                spotLight(Vec3(0.1, 0, 0), Vec3(0, 0, 1), RGB(1.0), 30, 5)};
    for (const Image &i : renderChecked(d, "light inside")) EXPECT_GT(imageMax(i), 0.0);
}

TEST(Stress, CameraInsideTheVolume) {
    TempDir dir;
    SceneDesc d = cubeScene(dir);
    d.camera = camera(Vec3(0.05, 0.02, 0.1), Vec3(0, 0, 1), 60, kRes, kRes);
    for (const Image &i : renderChecked(d, "camera inside")) EXPECT_GT(imageMax(i), 0.0);
}

TEST(Stress, LightsOfPowerZero) {
    TempDir dir;
    SceneDesc d = cubeScene(dir);
    d.lights = {directionalLight(Vec3(0, -1, 0), RGB(0.0)), pointLight(Vec3(0, 2, 0), RGB(0.0))};
    for (const Image &i : renderChecked(d, "lights of power 0")) EXPECT_EQ(imageMax(i), 0.0);
}

TEST(Stress, OneByOnePixel) {
    TempDir dir;
    SceneDesc d = cubeScene(dir);
    d.camera.width = d.camera.height = 1;
    for (const Image &i : renderChecked(d, "1x1")) EXPECT_EQ(i.rgba.size(), 4u);
}

// ---------------------------------------------------------------------------------------------
// Responsiveness: a SIGINT stops both passes of a dense white medium promptly
// ---------------------------------------------------------------------------------------------

TEST(Stress, CancellationStopsDenseWalks) {
    TempDir dir;
    SceneDesc d = denseWhiteScene(dir);
    d.render.photons = 320000;  // ~40000 emitted of ~1e5 scatterings each (8 kept): an hour without the signal
    d.camera = camera(Vec3(0, 0, 0.1), Vec3(0, 0, 1), 60, 64, 64);  // paths start inside
    d.render.spp = 1;
    std::unique_ptr<Scene> scene = Scene::load(d);
    const CancelScope reset;
    auto cancelSoon = [] {
        return std::thread([] {
            std::this_thread::sleep_for(std::chrono::milliseconds(200));
            cancelSignal().store(SIGINT);
        });
    };

    // Pass 1.
    std::thread t1 = cancelSoon();
    PhotonPassStats stats;
    const std::vector<Photon> photons = tracePhotons(*scene, d.render, stats, nullptr);
    t1.join();
    EXPECT_LT(stats.emitted, uint64_t(d.render.photons)) << "the pass did not stop early";
    EXPECT_THROW(throwIfCancelled(), Error);
    cancelSignal().store(0);

    // Pass 2, path tracer (its walks are the same spectral tracking).
    RenderSettings st = d.render;
    st.integrator = Integ::Path;
    const SceneView pathView{scene->media(), scene->lights(), nullptr, st};
    std::unique_ptr<Integrator> path = createIntegrator(pathView);
    std::thread t2 = cancelSoon();
    RenderLoopStats rstats;
    const Image img = renderImage(scene->camera(), *path, st, false, rstats, nullptr);
    t2.join();
    expectImageFinite(img, "cancelled path render");
}

// ---------------------------------------------------------------------------------------------
// The command line: requests beyond --max-memory are refused before anything is allocated
// ---------------------------------------------------------------------------------------------

namespace {

struct RunResult {
    int exitCode = -1;
    std::string err;
};

std::string quote(const std::string &s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

RunResult runCli(const TempDir &dir, const std::string &args) {
    const std::string err = dir.file("stderr.txt");
    const std::string cmd = quote(VDBP_BINARY) + " " + args + " >/dev/null 2>" + quote(err);
    const int status = std::system(cmd.c_str());
    RunResult r;
    r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::ifstream in(err);
    std::ostringstream os;
    os << in.rdbuf();
    r.err = os.str();
    fs::remove(err);
    return r;
}

/// Writes a small scene file for the cube of cubeScene.
std::string writeSceneFile(const TempDir &dir) {
    cubeScene(dir);  // writes cube.vdb
    const std::string path = dir.file("scene.json");
    std::ofstream(path) << R"({
  "camera": {"position": [0.3, 0.2, 3], "look_at": [0, 0, 0], "fov": 30, "resolution": [6, 6]},
  "volumes": [{"file": ")" << dir.file("cube.vdb") << R"(", "sigma_a": 0.5, "sigma_s": 4}],
  "lights": [{"type": "directional", "direction": [-1, -1, -0.5], "irradiance": 2}],
  "render": {"photons": 1000, "spp": 1}
})";
    return path;
}

/// One line on stderr, exit code 6, and nothing but the inputs left in the folder.
void expectRefused(const TempDir &dir, const RunResult &r, const std::string &needle) {
    EXPECT_EQ(r.exitCode, int(kExitOutOfMemory)) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    for (const auto &e : fs::directory_iterator(dir.path())) {
        const std::string f = e.path().filename();
        EXPECT_TRUE(f == "scene.json" || f == "cube.vdb") << "left behind: " << f;
    }
}

}  // namespace

TEST(Stress, HugeResolutionIsRefusedBeforeAllocating) {
    TempDir dir;
    const std::string scene = writeSceneFile(dir), out = dir.file("out.exr");
    const std::string base = "render " + quote(scene) + " -o " + quote(out) + " -q";
    RunResult r = runCli(dir, base + " --resolution 100000 100000 --max-memory 8G");
    expectRefused(dir, r, "resolution 100000x100000 needs 149.01 GiB of image buffers, over "
                          "--max-memory 8.00 GiB");
    // Without --max-memory the machine's memory is the limit.
    if (machineMemoryBytes() < (uint64_t(140) << 30)) {
        r = runCli(dir, base + " --resolution 100000 100000");
        expectRefused(dir, r, "over the machine's memory");
    }
    // The bare-.vdb quick look takes the same check.
    r = runCli(dir, "render " + quote(dir.file("cube.vdb")) + " -o " + quote(out) +
                        " -q --resolution 100000 100000 --max-memory 8G");
    expectRefused(dir, r, "of image buffers");
}

TEST(Stress, PhotonCountOverTheBudgetIsRefused) {
    TempDir dir;
    const std::string scene = writeSceneFile(dir), out = dir.file("out.exr");
    const std::string base = "render " + quote(scene) + " -o " + quote(out) + " -q";
    RunResult r = runCli(dir, base + " --photons 100000000 --max-memory 1G");
    expectRefused(dir, r, "100000000 stored photons need about");
    EXPECT_NE(r.err.find("--max-memory 1.00 GiB"), std::string::npos) << r.err;
    if (machineMemoryBytes() < (uint64_t(250) << 30)) {
        r = runCli(dir, base + " --photons 4000000000");
        expectRefused(dir, r, "over the machine's memory");
    }
    // The path tracer needs no photon map: the same count is no reason to refuse it.
    r = runCli(dir, base + " --photons 100000000 --max-memory 1G --integrator path");
    EXPECT_EQ(r.exitCode, 0) << r.err;
}
