// Emission-only absorbing slab: σ_s = 0, colour emission Le from a constant grid. Along a ray
// through the slab, L = Le·(1 − e^{−σ_a·d}) (+ e^{−σ_a·d}·L_env behind it), for both integrators:
// the photon ray marcher to 1e-3 relative, the path tracer within 4 standard errors.
//
// The emission grid is two voxels larger than the density on every side, so Le is constant
// wherever σ_a is not zero (over the trilinear fringe too) and the formula is exact. The slab is
// one unit thick along x in 256 voxels, as in test_transmittance.cpp, so the marcher's noise in
// the fringe stays far below the tolerance.
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace vdbp;
using namespace vdbp::test;

namespace {

const openvdb::Coord kDims(256, 16, 16);
const Vec3 kVoxel(1.0 / 256, 1.0 / 16, 1.0 / 16);
constexpr double kThickness = 1.0;
const RGB kColor(1.5, 0.7, 0.2);
constexpr double kScale = 2.0;  // Le = color·scale·grid = (3, 1.4, 0.4)
const Ray kAxisRay{Vec3(3, 0, 0), Vec3(-1, 0, 0)};

class EmissiveSlab : public testing::Test {
protected:
    static void SetUpTestSuite() {
        dir_ = new TempDir();
        vdb_ = dir_->file("slab.vdb");
        writeVdb(vdb_, {makeBoxGrid("density", kDims, kVoxel, 1.0f),
                        makeBoxGrid("glow", kDims + openvdb::Coord(4), kVoxel, 1.0f)});
    }
    static void TearDownTestSuite() {
        delete dir_;
        dir_ = nullptr;
    }

    static SceneDesc scene(double tau, RenderSettings::Integrator integrator, double envRadiance = 0) {
        SceneDesc d;
        d.camera = camera(Vec3(3, 0, 0), Vec3(0, 0, 0), 1.0, 9, 9);
        VolumeDesc v = volumeDesc(vdb_, RGB(tau / kThickness), RGB(0.0));
        setColorEmission(v, "glow", kColor, kScale);
        d.volumes.push_back(v);
        if (envRadiance > 0) d.lights.push_back(environmentLight(RGB(envRadiance)));
        d.render.integrator = integrator;
        d.render.spp = 4;
        return d;
    }

    static TempDir *dir_;
    static std::string vdb_;
};
TempDir *EmissiveSlab::dir_ = nullptr;
std::string EmissiveSlab::vdb_;

RGB expectedRadiance(double tau, double envRadiance) {
    const double T = std::exp(-tau);
    return kColor * kScale * (1.0 - T) + RGB(envRadiance * T);
}

}  // namespace

TEST_F(EmissiveSlab, PhotonMarcherMatchesClosedForm) {
    for (double tau : {0.3, 2.0, 6.0}) {
        TestRenderer r(scene(tau, RenderSettings::Integrator::Photon));
        EXPECT_FALSE(r.scene().needsPhotons()) << "nothing scatters";
        EXPECT_TRUE(r.scene().media().hasEmission());
        const RGB expected = expectedRadiance(tau, 0.0);
        const RayEstimate e = r.evalRay(kAxisRay, 16);
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(e.mean[c], expected[c], 1e-3 * expected[c]) << "tau " << tau << " channel " << c;
            EXPECT_NEAR(e.emission[c], expected[c], 1e-3 * expected[c]) << "tau " << tau << " channel " << c;
        }
        const Image img = r.render();
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(img.pixel(4, 4)[c], expected[c], 1e-3 * expected[c]) << "tau " << tau << " channel " << c;
    }
}

TEST_F(EmissiveSlab, PhotonMarcherInFrontOfEnvironment) {
    const double tau = 1.0, env = 0.5;
    TestRenderer r(scene(tau, RenderSettings::Integrator::Photon, env));
    const RGB expected = expectedRadiance(tau, env);
    const RayEstimate e = r.evalRay(kAxisRay, 16);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(e.mean[c], expected[c], 1e-3 * expected[c]) << "channel " << c;
    EXPECT_NEAR(e.background.r, env * std::exp(-tau), 1e-4);
}

TEST_F(EmissiveSlab, PathTracerMatchesClosedForm) {
    for (double tau : {0.3, 2.0}) {
        TestRenderer r(scene(tau, RenderSettings::Integrator::Path, 0.5));
        const RGB expected = expectedRadiance(tau, 0.5);
        const RayEstimate e = r.evalRay(kAxisRay, 200000);
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(e.mean[c], expected[c], 4 * e.stdError[c] + 1e-9)
                << "tau " << tau << " channel " << c << ": stderr " << e.stdError[c];
        EXPECT_LT(e.stdError.r, 0.01 * expected.r) << "the check should be tight";
    }
}
