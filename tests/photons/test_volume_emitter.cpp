// Emission photons carry the whole emitted power, 4π ∫ σ_a·Le dV, of the field pass 2 reads.
//
// Lookups interpolate the emission grid trilinearly, so a voxel's emission spreads over the
// cells of its 26 neighbours: a single emitting voxel puts only 0.75³ = 42% of its light in its
// own cell. The photon source (photons/volume_emitter.h) must start photons in those neighbour
// cells too, or every emitted photon's light (the map's share of a fire's glow) reads low by
// what the rims of the flame emit. Each case compares the mean power of emitted photons with a
// quadrature of the medium's own σ_a·Le lookups over a fine lattice, and, for the single voxel,
// with the closed form σ_a·Le·(voxel volume) (a trilinear hat integrates to one voxel per axis).
#include "support/test_scenes.h"

#include "core/rng.h"
#include "photons/volume_emitter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

using namespace vdbp;
using namespace vdbp::test;

namespace {

constexpr int kN = 12;            // density cube: n³ voxels of 1
constexpr double kVoxel = 0.125;  // world edge of a voxel
const RGB kSigmaA(2.0, 1.0, 0.5);
const RGB kColor(1.0, 0.5, 0.25);
constexpr double kScale = 3.0;

struct Pattern {
    std::string name;
    VoxelFn glow;  ///< the emission grid's voxels (on the density's transform)
};

/// 4π ∫ σ_a·Le dV by the midpoint rule on a lattice `sub` times finer than the voxels, over the
/// media's bounds (the emission field is trilinear within each sub-cell's span).
RGB quadraturePower(const Scene &scene, int sub) {
    const Media &media = scene.media();
    Media::Accessor acc = media.accessor();
    const Box3 b = media.bounds();
    const double h = kVoxel / sub;
    RGB sum(0.0);
    for (double z = b.lo[2] + 0.5 * h; z < b.hi[2]; z += h)
        for (double y = b.lo[1] + 0.5 * h; y < b.hi[1]; y += h)
            for (double x = b.lo[0] + 0.5 * h; x < b.hi[0]; x += h)
                sum += media.sample(Vec3(x, y, z), acc, true).emission;
    return sum * (4.0 * kPi * h * h * h);
}

RGB meanPhotonPower(const Scene &scene, int count) {
    const VolumeEmitter *emitter = scene.emitter();
    Media::Accessor acc = scene.media().accessor();
    Rng rng(7, 1);
    RGB sum(0.0);
    for (int i = 0; i < count; ++i) {
        EmissionSample s;
        for (double &u : s.u) u = rng.uniform();
        sum += emitter->emitPhoton(s, rng, acc).power;
    }
    return sum / double(count);
}

}  // namespace

TEST(VolumeEmitter, PhotonsCarryTheWholeInterpolatedEmission) {
    const int c = kN / 2;
    const std::vector<Pattern> patterns = {
        {"one voxel", [=](int i, int j, int k) { return i == c && j == c && k == c ? 1.0f : 0.0f; }},
        {"a bar of three", [=](int i, int j, int k) { return j == c && k == c && std::abs(i - c) <= 1 ? 1.0f : 0.0f; }},
        {"a ramp", [=](int i, int j, int k) {
             return std::abs(i - c) <= 2 && std::abs(j - c) <= 2 && std::abs(k - c) <= 2 ? float(1 + i - c + 2) : 0.0f;
         }},
    };
    TempDir dir;
    for (const Pattern &p : patterns) {
        SCOPED_TRACE(p.name);
        const std::string vdb = dir.file("glow.vdb");
        writeVdb(vdb, {makeCubeGrid("density", kN, kVoxel, 1.0f), makeCubeGrid("glow", kN, kVoxel, p.glow)});
        SceneDesc d;
        d.camera = camera(Vec3(0, 0, 4), Vec3(0, 0, 0), 1.0, 4, 4);
        VolumeDesc v = volumeDesc(vdb, kSigmaA, RGB(1.0));
        setColorEmission(v, "glow", kColor, kScale);
        d.volumes.push_back(v);
        d.render.integrator = RenderSettings::Integrator::Path;  // no photon pass: the emitter alone
        TestRenderer r(d);
        ASSERT_NE(r.scene().emitter(), nullptr);

        const RGB expected = quadraturePower(r.scene(), 8);
        if (p.name == "one voxel") {
            // The closed form checks the quadrature (and so the convention of voxel centres).
            const RGB exact = kSigmaA * kColor * (kScale * 4.0 * kPi * kVoxel * kVoxel * kVoxel);
            for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(expected[ch], exact[ch], 1e-6 * exact[ch]);
        }
        const RGB mean = meanPhotonPower(r.scene(), 400000);
        for (int ch = 0; ch < 3; ++ch)
            EXPECT_NEAR(mean[ch] / expected[ch], 1.0, 0.01) << "channel " << ch << ": " << mean[ch] << " against "
                                                            << expected[ch];
    }
}
