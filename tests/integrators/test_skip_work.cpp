// Work a scene does not need is skipped, and skipping it leaves the image unchanged.
//
// Each case renders a small scene and reads the render loop's work counts (core/work_counts.h:
// march steps, density and emission lookups, shadow rays, photon queries, summed over threads):
//   - a volume outside the view frustum: no march step, no lookup; the image equals the render
//     of the same scene with no volume at all, bit for bit;
//   - an empty grid: no lookup, the background;
//   - nothing scatters (σ_s = 0), or no light has power: no photon pass, and the photon
//     integrator's image equals the single-scattering integrator's bit for bit;
//   - no emission grid: no emission lookup, and the image of an emission grid of zeros;
//   - a spot light pointing away from the volume: no shadow ray, and the image equals the scene
//     without that light;
//   - empty majorant cells cost nothing: a camera ray through a hollow (two slabs with empty
//     space between them) makes no more march steps than through the two slabs side by side,
//     shadow rays across the hollow no more lookups, and a pure absorber's image is the same;
//   - only the grids the scene names are read (the -v log of the command line lists them), and
//     a file with more grids renders the image of the density alone.
// Local majorants (a thin region beside a dense one costs what the thin medium does) and the
// Russian roulette on low transmittance (fewer lookups across a dense slab, unbiased):
// tests/media/test_transmittance.cpp, SkipWorkMedia.*.
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>

using namespace vdbp;
using namespace vdbp::test;

namespace {

constexpr int kN = 16;
constexpr double kVoxel = 1.0 / 16;

/// An 8×8 view of a unit cube of density 1 at the origin, lit by a directional light and a sky.
SceneDesc cubeScene(const std::string &vdb, RenderSettings::Integrator integrator) {
    SceneDesc d;
    d.camera = camera(Vec3(0.3, 0.2, 3), Vec3(0, 0, 0), 30.0, 8, 8);
    d.volumes.push_back(volumeDesc(vdb, RGB(0.2), RGB(2.0), 0.3));
    d.lights.push_back(directionalLight(Vec3(-0.3, -1, -0.2), RGB(2.0)));
    d.lights.push_back(environmentLight(RGB(0.1, 0.12, 0.15), true));
    d.render.integrator = integrator;
    d.render.spp = 4;
    d.render.photons = 6740;  // stored: what 20000 emitted stored
    return d;
}

struct Rendered {
    Image img;
    WorkCounts work;
    bool photonPass = false;
};

Rendered renderWithCounts(const SceneDesc &d) {
    TestRenderer r(d);
    RenderLoopStats stats;
    Rendered out;
    out.img = r.render(&stats);
    out.work = stats.work;
    out.photonPass = r.photonMap() != nullptr;
    return out;
}

bool sameBits(const Image &a, const Image &b) {
    return a.width == b.width && a.height == b.height && a.rgba == b.rgba;
}

class SkipWork : public testing::Test {
protected:
    void SetUp() override {
        vdb_ = dir_.file("cube.vdb");
        writeVdb(vdb_, {makeCubeGrid("density", kN, kVoxel, 1.0f)});
    }
    TempDir dir_;
    std::string vdb_;
};

}  // namespace

TEST_F(SkipWork, VolumeOutsideTheFrustumCostsNoMarching) {
    SceneDesc d = cubeScene(vdb_, RenderSettings::Integrator::Photon);
    d.camera = camera(Vec3(0, 0, 3), Vec3(0, 0, 6), 30.0, 8, 8);  // looking away from the cube
    const Rendered away = renderWithCounts(d);
    EXPECT_EQ(away.work.marchSteps, 0u);
    EXPECT_EQ(away.work.densityLookups, 0u);
    EXPECT_EQ(away.work.shadowRays, 0u);
    EXPECT_EQ(away.work.photonQueries, 0u);
    // The same view of the sky without the volume (and so without a photon pass).
    SceneDesc none = d;
    none.volumes.clear();
    EXPECT_TRUE(sameBits(away.img, renderWithCounts(none).img));
    // Seen, the cube costs marching (the counts are not zero by construction).
    const Rendered seen = renderWithCounts(cubeScene(vdb_, RenderSettings::Integrator::Photon));
    EXPECT_GT(seen.work.marchSteps, 0u);
    EXPECT_GT(seen.work.densityLookups, 0u);
    EXPECT_GT(seen.work.shadowRays, 0u);
    EXPECT_GT(seen.work.photonQueries, 0u);
}

TEST_F(SkipWork, EmptyGridRendersTheBackgroundWithoutLookups) {
    const std::string empty = dir_.file("empty.vdb");
    {
        auto g = openvdb::FloatGrid::create(0.0f);
        g->setName("density");
        writeVdb(empty, {g});
    }
    for (auto integrator : {RenderSettings::Integrator::Photon, RenderSettings::Integrator::Path}) {
        SceneDesc d = cubeScene(empty, integrator);
        const Rendered r = renderWithCounts(d);
        EXPECT_FALSE(r.photonPass);
        EXPECT_EQ(r.work.densityLookups, 0u) << integratorName(integrator);
        EXPECT_EQ(r.work.marchSteps, 0u) << integratorName(integrator);
        // Every pixel is the visible sky.
        for (int i = 0; i < 64; ++i) {
            EXPECT_FLOAT_EQ(r.img.rgba[size_t(i) * 4 + 0], 0.1f);
            EXPECT_FLOAT_EQ(r.img.rgba[size_t(i) * 4 + 2], 0.15f);
        }
    }
}

TEST_F(SkipWork, NoPhotonPassWhenNothingScatters) {
    SceneDesc d = cubeScene(vdb_, RenderSettings::Integrator::Photon);
    d.volumes[0].sigmaS = RGB(0.0);  // a pure absorber
    const Rendered photon = renderWithCounts(d);
    EXPECT_FALSE(photon.photonPass);
    EXPECT_EQ(photon.work.photonQueries, 0u);
    EXPECT_EQ(photon.work.shadowRays, 0u);  // nothing scatters the light towards the camera
    EXPECT_TRUE(sameBits(photon.img, renderWithCounts(withIntegrator(d, RenderSettings::Integrator::Single)).img));
}

TEST_F(SkipWork, NoPhotonPassWhenNoLightHasPower) {
    SceneDesc d = cubeScene(vdb_, RenderSettings::Integrator::Photon);
    d.lights[0].irradiance = RGB(0.0);
    d.lights[1].radiance = RGB(0.0);
    const Rendered photon = renderWithCounts(d);
    EXPECT_FALSE(photon.photonPass);
    EXPECT_EQ(photon.work.shadowRays, 0u);  // lights that carry nothing get no shadow ray
    EXPECT_TRUE(sameBits(photon.img, renderWithCounts(withIntegrator(d, RenderSettings::Integrator::Single)).img));
    for (float v : photon.img.rgba) EXPECT_TRUE(std::isfinite(v) && v >= 0.0f);
}

TEST_F(SkipWork, NoEmissionLookupsWithoutAnEmissionGrid) {
    const Rendered r = renderWithCounts(cubeScene(vdb_, RenderSettings::Integrator::Photon));
    EXPECT_EQ(r.work.emissionLookups, 0u);
    // With a temperature-free colour emission grid the lookups happen (the count is live).
    const std::string fire = dir_.file("fire.vdb");
    writeVdb(fire, {makeCubeGrid("density", kN, kVoxel, 1.0f), makeCubeGrid("flame", kN, kVoxel, 1.0f)});
    SceneDesc d = cubeScene(fire, RenderSettings::Integrator::Photon);
    setColorEmission(d.volumes[0], "flame", RGB(1.0, 0.5, 0.2));
    EXPECT_GT(renderWithCounts(d).work.emissionLookups, 0u);
}

TEST_F(SkipWork, AnAllZeroEmissionGridCostsLookupsButNotTheImage) {
    // The image without an emission grid is the image with one that emits nothing, bit for bit:
    // skipping the emission work changes nothing but the work.
    const std::string zero = dir_.file("zero_flame.vdb");
    writeVdb(zero, {makeCubeGrid("density", kN, kVoxel, 1.0f), makeCubeGrid("flame", kN, kVoxel, 0.0f)});
    // The final gather's "auto" is off in emitting media (docs/scene-format.md), so it is set.
    for (auto integrator : {RenderSettings::Integrator::Photon, RenderSettings::Integrator::Single}) {
        SceneDesc d = cubeScene(zero, integrator), plain = cubeScene(vdb_, integrator);
        d.render.finalGather = plain.render.finalGather = true;
        setColorEmission(d.volumes[0], "flame", RGB(1.0, 0.5, 0.2));
        const Rendered with = renderWithCounts(d);
        const Rendered without = renderWithCounts(plain);
        EXPECT_GT(with.work.emissionLookups, 0u) << integratorName(integrator);
        EXPECT_EQ(without.work.emissionLookups, 0u) << integratorName(integrator);
        EXPECT_TRUE(sameBits(with.img, without.img)) << integratorName(integrator);
    }
}

TEST_F(SkipWork, GridsTheSceneDoesNotNameChangeNothing) {
    // A cache with more grids than the scene names (a temperature, a vec3 velocity) renders the
    // image of a file holding the density alone, bit for bit (what is read: SkipWorkCli below).
    const std::string cache = dir_.file("cache.vdb");
    auto vel = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    vel->setName("vel");
    vel->tree().setValue(openvdb::Coord(0, 0, 0), openvdb::Vec3s(1, 2, 3));
    writeVdb(cache, {makeCubeGrid("temperature", kN, kVoxel, 2.0f), vel, makeCubeGrid("density", kN, kVoxel, 1.0f)});
    for (auto integrator : {RenderSettings::Integrator::Photon, RenderSettings::Integrator::Path}) {
        const Rendered a = renderWithCounts(cubeScene(cache, integrator));
        const Rendered b = renderWithCounts(cubeScene(vdb_, integrator));
        EXPECT_TRUE(sameBits(a.img, b.img)) << integratorName(integrator);
        EXPECT_EQ(a.work.densityLookups, b.work.densityLookups) << integratorName(integrator);
    }
}

TEST_F(SkipWork, SpotLightPointingAwayGetsNoShadowRays) {
    SceneDesc base = cubeScene(vdb_, RenderSettings::Integrator::Single);
    base.lights.clear();
    base.lights.push_back(environmentLight(RGB(0.1, 0.12, 0.15), true));
    SceneDesc d = base;
    d.lights.push_back(spotLight(Vec3(0, 2, 0), Vec3(0, 1, 0), RGB(50.0), 20.0, 5.0));  // points up, away
    const Rendered withSpot = renderWithCounts(d);
    const Rendered without = renderWithCounts(base);
    EXPECT_EQ(withSpot.work.shadowRays, without.work.shadowRays);  // the sky's only
    EXPECT_TRUE(sameBits(withSpot.img, without.img));
    // Pointing at the cube, it gets shadow rays.
    d.lights.back().direction = Vec3(0, -1, 0);
    EXPECT_GT(renderWithCounts(d).work.shadowRays, without.work.shadowRays);
}

TEST_F(SkipWork, EmptySpaceBetweenVolumesCostsNoSteps) {
    // Two thin slabs 4 apart along the camera axis, and the same slabs touching: the camera
    // rays march the same number of steps (the empty majorant cells between them are skipped).
    auto slabs = [&](double gap, const std::string &name) {
        const std::string f = dir_.file(name);
        auto grid = openvdb::FloatGrid::create(0.0f);
        grid->setName("density");
        grid->setTransform(openvdb::math::Transform::createLinearTransform(kVoxel));
        auto acc = grid->getAccessor();
        const int g = int(std::lround(gap / kVoxel));
        for (int i = -8; i < 8; ++i)
            for (int j = -8; j < 8; ++j)
                for (int k = 0; k < 4; ++k) {
                    acc.setValue(openvdb::Coord(i, j, k), 1.0f);
                    acc.setValue(openvdb::Coord(i, j, k + 4 + g), 1.0f);
                }
        writeVdb(f, {grid});
        SceneDesc d = cubeScene(f, RenderSettings::Integrator::Single);
        d.camera = camera(Vec3(0.01, 0.02, 6), Vec3(0.01, 0.02, 0), 4.0, 4, 4);  // inside the slabs' extent
        struct Slabs {
            SceneDesc desc;
            WorkCounts work;
        };
        return Slabs{d, renderWithCounts(d).work};
    };
    const double gap = 4.0;
    const WorkCounts apart = slabs(gap, "apart.vdb").work, together = slabs(0.0, "together.vdb").work;
    EXPECT_GT(together.marchSteps, 0u);
    // Marching the gap would cost a step per voxel per camera sample (16 pixels × 4 spp); the
    // slabs' extra faces cost some (the leaves' empty halves next to each face, the step
    // halvings at the density edges: measured ~17 steps a sample for 2 apart), far less.
    const uint64_t gapSteps = uint64_t(16 * 4) * uint64_t(std::lround(gap / kVoxel));
    EXPECT_LT(apart.marchSteps, together.marchSteps + gapSteps / 2)
        << "apart " << apart.marchSteps << ", together " << together.marchSteps;

    // Shadow rays (traced, not read from the shadow cache) from the far slab cross the gap
    // towards a light behind the camera: their lookups do not grow with it. The shadow rays'
    // lookups are the lit render's less those of the same render lit by a spot light that points
    // away (no shadow ray, the same march). Ratio tracking across the gap at the slabs' σ_t
    // (2.2) would cost ~8.8 lookups for each shadow ray from the far slab, about half of them.
    const auto shadowLookups = [&](const SceneDesc &d, uint64_t &rays) {
        SceneDesc s = d;
        s.render.shadowCache = false;
        s.lights = {directionalLight(Vec3(0, 0, -1), RGB(2.0))};
        const WorkCounts lit = renderWithCounts(s).work;
        s.lights = {spotLight(Vec3(0, 0, -3), Vec3(0, 0, -1), RGB(50.0), 20.0, 5.0)};
        const WorkCounts away = renderWithCounts(s).work;
        EXPECT_EQ(away.shadowRays, 0u);
        EXPECT_EQ(lit.shadowCacheLookups, 0u);
        // (the same march but for its jitter: the shadow rays draw from the same stream)
        EXPECT_NEAR(double(lit.marchSteps), double(away.marchSteps), 0.05 * double(away.marchSteps));
        rays = lit.shadowRays;
        return double(lit.densityLookups) - double(away.densityLookups);
    };
    uint64_t raysApart = 0, raysTogether = 0;
    const double sApart = shadowLookups(slabs(gap, "apart.vdb").desc, raysApart);
    const double sTogether = shadowLookups(slabs(0.0, "together.vdb").desc, raysTogether);
    std::cout << "shadow rays " << raysApart << " (apart), " << raysTogether << " (together); their lookups "
              << sApart << ", " << sTogether << "\n";
    ASSERT_GT(raysApart, 100u);
    EXPECT_LT(sApart / double(raysApart), sTogether / double(raysTogether) + 0.25 * 0.5 * 2.2 * gap);
    // And the gap changes no pixel beyond the noise: a pure absorber's transmittance is the same
    // through the slabs apart and together (e^{−2·4 voxels·σ_a}, the sky behind).
    const auto absorber = [&](const SceneDesc &d) {
        SceneDesc s = d;
        s.volumes[0].sigmaS = RGB(0.0);
        s.volumes[0].sigmaA = RGB(4.0);
        s.lights = {environmentLight(RGB(1.0), true)};
        return renderWithCounts(s).img;
    };
    // (The jittered march is noisy at the four density edges: ~0.5% a pixel at 4 spp.)
    const Image ia = absorber(slabs(gap, "apart.vdb").desc), it = absorber(slabs(0.0, "together.vdb").desc);
    const double expected = std::exp(-4.0 * 2 * 4 * kVoxel);
    double meanApart = 0, meanTogether = 0;
    const size_t pixels = ia.rgba.size() / 4;
    for (size_t i = 0; i < pixels; ++i) {
        EXPECT_NEAR(ia.rgba[4 * i], expected, 0.02 * expected) << i;
        meanApart += ia.rgba[4 * i] / double(pixels);
        meanTogether += it.rgba[4 * i] / double(pixels);
    }
    EXPECT_NEAR(meanApart, expected, 3e-3 * expected);
    EXPECT_NEAR(meanApart, meanTogether, 3e-3 * expected);
}

TEST(SkipWorkCli, ReadsOnlyTheGridsTheSceneNames) {
    TempDir dir;
    const std::string vdb = dir.file("cache.vdb");
    auto vel = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    vel->setName("vel");
    vel->tree().setValue(openvdb::Coord(0, 0, 0), openvdb::Vec3s(1, 2, 3));
    writeVdb(vdb, {makeCubeGrid("density", kN, kVoxel, 1.0f), makeCubeGrid("temperature", kN, kVoxel, 2.0f), vel});
    const std::string scene = dir.file("scene.json");
    std::ofstream(scene) << R"({"camera": {"position": [0, 0, 3], "look_at": [0, 0, 0], "fov": 30,
        "resolution": [8, 8]}, "volumes": [{"file": "cache.vdb", "sigma_s": 1}],
        "lights": [{"type": "directional", "direction": [0, -1, 0]}],
        "render": {"spp": 1, "photons": 125}})";
    const std::string log = dir.file("log.txt");
    const std::string cmd = std::string(VDBP_BINARY) + " render " + scene + " -o " + dir.file("out.exr") +
                            " -v 2> " + log;
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    std::stringstream ss;
    ss << std::ifstream(log).rdbuf();
    const std::string text = ss.str();
    EXPECT_NE(text.find("grid 'density'"), std::string::npos) << text;
    EXPECT_EQ(text.find("temperature"), std::string::npos) << text;
    EXPECT_EQ(text.find("'vel'"), std::string::npos) << text;
    EXPECT_NE(text.find("pass 2 work:"), std::string::npos) << text;
}

// The read sandbox's child costs a fork, not a fresh start of the program (~35 ms of library
// loading, twice vdb_render's whole start-up): the first read comes before any worker thread
// exists (main stops log4cplus's idle pool), and a volume's grids share one child.
TEST(SkipWorkCli, ReadsAVolumesGridsInOneForkedReaderProcess) {
    TempDir dir;
    const std::string vdb = dir.file("fire.vdb");
    writeVdb(vdb, {makeCubeGrid("density", kN, kVoxel, 1.0f), makeCubeGrid("temperature", kN, kVoxel, 2.0f)});
    const std::string scene = dir.file("scene.json");
    std::ofstream(scene) << R"({"camera": {"position": [0, 0, 3], "look_at": [0, 0, 0], "fov": 30,
        "resolution": [4, 4]}, "volumes": [{"file": "fire.vdb", "sigma_s": 1,
        "emission": {"grid": "temperature", "mode": "color", "color": [1, 0.5, 0.1]}}],
        "lights": [{"type": "directional", "direction": [0, -1, 0]}],
        "render": {"spp": 1, "integrator": "single"}})";
    const std::string log = dir.file("log.txt");
    const std::string cmd = "env -u VDBP_NO_SANDBOX " + std::string(VDBP_BINARY) + " render " + scene +
                            " -o " + dir.file("out.exr") + " -v 2> " + log;
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    std::stringstream ss;
    ss << std::ifstream(log).rdbuf();
    const std::string text = ss.str();
    const std::string checked = "checked in a reader process";
    const size_t first = text.find(checked);
    EXPECT_NE(text.find("grids 'density' and 'temperature' " + checked + " (forked, "), std::string::npos)
        << text;
    EXPECT_EQ(text.find(checked, first + checked.size()), std::string::npos)
        << "more than one reader process:\n" << text;
    EXPECT_NE(text.find("grid 'temperature' ("), std::string::npos) << text;
}
