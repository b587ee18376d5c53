// vdb_photon — light transport with surfaces: the volume caustic of a glass sphere,
// the shaft behind an occluder's opening, and energy through a dielectric in a white furnace;
// each checked against the path tracer (the unbiased reference) at matched settings.
//
// Radiance is compared along single camera rays (TestRenderer::evalRay: many independent
// samples of one ray, mean and standard error), which keeps every case to a few seconds.
#include <gtest/gtest.h>

#include <iostream>

#include "support/test_scenes.h"

namespace vdbp::test {
namespace {

MaterialDesc material(MaterialDesc::Type type, double ior = 1.5, const RGB &albedo = RGB(0.8)) {
    MaterialDesc m;
    m.type = type;
    m.ior = ior;
    m.albedo = albedo;
    return m;
}

SurfaceDesc sphere(const Vec3 &c, double r, const MaterialDesc &m) {
    SurfaceDesc s;
    s.type = SurfaceDesc::Type::Sphere;
    s.center = c;
    s.radius = r;
    s.material = m;
    return s;
}

SurfaceDesc quad(const Vec3 &corner, const Vec3 &eu, const Vec3 &ev, const MaterialDesc &m) {
    SurfaceDesc s;
    s.type = SurfaceDesc::Type::Quad;
    s.corner = corner;
    s.edgeU = eu;
    s.edgeV = ev;
    s.material = m;
    return s;
}

/// A horizontal camera ray along +z at height y, offset x.
Ray rayAlongZ(double x, double y) {
    return {Vec3(x, y, -3.0), Vec3(0, 0, 1)};
}

void report(const char *what, const RayEstimate &e) {
    std::cout << "[ surfaces ] " << what << ": " << e.mean.average() << " ± "
              << e.stdError.average() << " (" << e.samples << " samples)" << std::endl;
}

class SurfaceTransport : public testing::Test {
protected:
    static void SetUpTestSuite() {
        dir_ = new TempDir();
        // A smoke slab 2 × 0.8 × 0.5 (0.05 voxels; thin along the camera rays), top at y = 0.1.
        slab_ = dir_->file("slab.vdb");
        writeVdb(slab_, {makeBoxGrid("density", openvdb::Coord(40, 16, 10), Vec3(0.05), 1.0f,
                                     Vec3(0, -0.3, 0))});
    }
    static void TearDownTestSuite() {
        delete dir_;
        dir_ = nullptr;
    }

    /// The caustic scene: a glass sphere (r 0.4, centre y 0.55) under a 0.2 × 0.2 quad light
    /// at y = 2 focuses it about y ≈ −0.45 inside the slab (thin-lens estimate).
    static SceneDesc causticScene(RenderSettings::Integrator integrator) {
        SceneDesc d;
        d.camera = camera(Vec3(0, 0, -3), Vec3(0, 0, 0), 40, 8, 8);
        d.volumes.push_back(volumeDesc(slab_, RGB(0.05), RGB(1.0)));
        d.lights.push_back(
            quadLight(Vec3(-0.2, 2.0, -0.2), Vec3(0.4, 0, 0), Vec3(0, 0, 0.4), RGB(75.0)));
        d.surfaces.push_back(
            sphere(Vec3(0, 0.55, 0), 0.4, material(MaterialDesc::Type::Dielectric)));
        d.render.integrator = integrator;
        d.render.photons = 21200;  // stored: what 400000 emitted stored
        d.render.gatherK = 32;
        return d;
    }

    static TempDir *dir_;
    static std::string slab_;
};
TempDir *SurfaceTransport::dir_ = nullptr;
std::string SurfaceTransport::slab_;

TEST_F(SurfaceTransport, VolumeCausticIsBrightAndMatchesThePathTracer) {
    const TestRenderer photon(causticScene(RenderSettings::Integrator::Photon));
    const TestRenderer path(causticScene(RenderSettings::Integrator::Path));
    ASSERT_NE(photon.photonMap(), nullptr);
    const Ray focus = rayAlongZ(0.0, -0.1), aside = rayAlongZ(0.8, -0.1);
    const RayEstimate pf = photon.evalRay(focus, 64), pa = photon.evalRay(aside, 64);
    const RayEstimate rf = path.evalRay(focus, 200000), ra = path.evalRay(aside, 100000);
    report("caustic focus, photon", pf);
    report("caustic focus, path", rf);
    report("beside the caustic, photon", pa);
    report("beside the caustic, path", ra);
    const double ratio = pf.mean.average() / rf.mean.average();
    std::cout << "[ surfaces ] focus photon / path " << ratio << ", focus / beside (path) "
              << rf.mean.average() / ra.mean.average() << std::endl;
    // Measured (400k photons emitted, k = 32): focus photon / path 1.06 ± 0.03, the focus 10 times
    // brighter than beside it; beside it photon / path 0.94 ± 0.04.
    EXPECT_GT(rf.mean.average(), 5.0 * ra.mean.average()) << "the focus is far brighter";
    EXPECT_GT(pf.mean.average(), 5.0 * pa.mean.average()) << "the focus is far brighter";
    EXPECT_NEAR(ratio, 1.0, 0.12);
    EXPECT_NEAR(pa.mean.average() / ra.mean.average(), 1.0, 0.15);
}

TEST_F(SurfaceTransport, ShaftBehindAnOpeningMatchesThePathTracer) {
    // Haze lit by a directional light from above through a 0.3-wide slit in an occluder
    // (two quads at y = 0.4, above the slab's top at 0.1): a vertical shaft at |x| < 0.15.
    SceneDesc d;
    d.camera = camera(Vec3(0, 0, -3), Vec3(0, 0, 0), 40, 8, 8);
    d.volumes.push_back(volumeDesc(slab_, RGB(0.05), RGB(0.6), 0.3));
    d.lights.push_back(directionalLight(Vec3(0, -1, 0), RGB(3.0)));
    const MaterialDesc occluder = material(MaterialDesc::Type::Occluder);
    d.surfaces.push_back(quad(Vec3(-3, 0.4, -3), Vec3(2.85, 0, 0), Vec3(0, 0, 6), occluder));
    d.surfaces.push_back(quad(Vec3(0.15, 0.4, -3), Vec3(2.85, 0, 0), Vec3(0, 0, 6), occluder));
    // 1034 stored of 300000 emitted (the occluders take most): an eighth of those, which the
    // budget's cap (kMaxEmittedPerStored) turns back into the same 300000 photons.
    d.render.photons = 37500;
    d.render.integrator = RenderSettings::Integrator::Photon;
    const TestRenderer photon(d);
    d.render.integrator = RenderSettings::Integrator::Path;
    const TestRenderer path(d);
    const Ray shaft = rayAlongZ(0.0, -0.3), shade = rayAlongZ(0.6, -0.3);
    const RayEstimate ps = photon.evalRay(shaft, 64), pd = photon.evalRay(shade, 64);
    const RayEstimate rs = path.evalRay(shaft, 40000), rd = path.evalRay(shade, 40000);
    report("shaft, photon", ps);
    report("shaft, path", rs);
    report("shadow, photon", pd);
    report("shadow, path", rd);
    // Measured: shaft photon / path 0.99, the shadow beside it ~80 times darker (what light is
    // there scattered out of the shaft).
    EXPECT_GT(rs.mean.average(), 5.0 * rd.mean.average());
    EXPECT_NEAR(ps.mean.average() / rs.mean.average(), 1.0, 0.05);
    EXPECT_NEAR(pd.mean.average(), rd.mean.average(),
                0.25 * rd.mean.average() + 4 * rd.stdError.average());
}

TEST_F(SurfaceTransport, SurfaceCausticMapMatchesThePathTracer) {
    // No medium: the glass sphere focuses the quad light onto a diffuse floor at y = −0.35.
    // The photon integrator sees it through the surface caustic map, the path tracer by
    // cosine bounces that reach the light through the glass.
    SceneDesc d = causticScene(RenderSettings::Integrator::Photon);
    d.volumes.clear();
    SurfaceDesc floor;
    floor.type = SurfaceDesc::Type::Plane;
    floor.point = Vec3(0, -0.35, 0);
    floor.material = material(MaterialDesc::Type::Diffuse, 1.5, RGB(0.5));
    d.surfaces.push_back(floor);
    // The estimate at the caustic's peak is blurred by the gather disc: measured photon / path
    // 0.81 at 400k photons emitted, 0.92 at 1.6M (k = 32), converging as the radius shrinks. It is one
    // k = 32 estimate at one point, so one photon map's realisation: ~18% relative noise
    // (1/√32). gcc's Release build gives 0.92, clang's ASan build (other rounding, so other
    // photon paths) 0.84; hence 30%. (To tighten it: average the estimate over several seeds.)
    d.render.photons = 111000;  // stored: what 1.6M emitted stored (the floor plane: unaimed)
    const TestRenderer photon(d);
    EXPECT_GT(photon.causticPhotons().size(), 1000u);
    d.render.integrator = RenderSettings::Integrator::Path;
    const TestRenderer path(d);
    const Vec3 eye(0, 1.5, -2);
    const Ray focus{eye, (Vec3(0, -0.35, 0) - eye).unit()},
        aside{eye, (Vec3(0.9, -0.35, 0) - eye).unit()};
    const RayEstimate pf = photon.evalRay(focus, 64), pa = photon.evalRay(aside, 64);
    const RayEstimate rf = path.evalRay(focus, 100000), ra = path.evalRay(aside, 20000);
    report("floor caustic, photon", pf);
    report("floor caustic, path", rf);
    report("floor beside, photon", pa);
    report("floor beside, path", ra);
    EXPECT_GT(rf.mean.average(), 3.0 * ra.mean.average()) << "the caustic is bright";
    EXPECT_NEAR(pf.mean.average() / rf.mean.average(), 1.0, 0.30);
    EXPECT_NEAR(pa.mean.average() / ra.mean.average(), 1.0, 0.05);
}

TEST_F(SurfaceTransport, DielectricSphereConservesEnergyInAFurnace) {
    // A glass sphere in a uniform environment of radiance 1, with a white (albedo 1) medium
    // filling and surrounding it: lossless glass and a lossless medium leave radiance 1 in
    // every direction outside the glass. Inside, radiance is η² = 2.25 (what the photons
    // carry); camera rays through the sphere see it scaled back by the refractions.
    SceneDesc d;
    d.camera = camera(Vec3(0, 0, -3), Vec3(0, 0, 0), 40, 8, 8);
    d.volumes.push_back(volumeDesc(slab_, RGB(0.0), RGB(1.5)));
    d.lights.push_back(environmentLight(RGB(1.0)));
    d.surfaces.push_back(sphere(Vec3(0, -0.3, 0), 0.2, material(MaterialDesc::Type::Dielectric)));
    // The photon integrator's three rays read one frozen photon map each: at 300k photons emitted they
    // were 1.021, 1.089, 0.989 with one realisation and within 8% with the previous, at 1M 1.026,
    // 1.041, 0.959, at 2M 1.005, 1.040, 0.984 (the per-sample noise is ±0.4–0.9%).
    d.render.photons = 135000;  // stored: what 1M emitted stored
    d.render.integrator = RenderSettings::Integrator::Path;
    const TestRenderer path(d);
    // Through the sphere's centre, off-centre (grazing: most of it reflected), and beside it.
    for (const Ray &r : {rayAlongZ(0, -0.3), rayAlongZ(0.15, -0.3), rayAlongZ(0.5, -0.3)}) {
        const RayEstimate e = path.evalRay(r, 20000);
        report("furnace, path", e);
        EXPECT_NEAR(e.mean.average(), 1.0, 0.02 + 4 * e.stdError.average());
    }
    d.render.integrator = RenderSettings::Integrator::Photon;
    const TestRenderer photon(d);
    for (const Ray &r : {rayAlongZ(0, -0.3), rayAlongZ(0.15, -0.3), rayAlongZ(0.5, -0.3)}) {
        const RayEstimate e = photon.evalRay(r, 64);
        report("furnace, photon", e);
        EXPECT_NEAR(e.mean.average(), 1.0, 0.08);
    }
    // Glass alone: every camera ray through it in the furnace sees exactly 1.
    d.volumes.clear();
    const TestRenderer glass(d);
    const RayEstimate e = glass.evalRay(rayAlongZ(0.1, -0.3), 256);
    EXPECT_NEAR(e.mean.average(), 1.0, 1e-9);
}

}  // namespace
}  // namespace vdbp::test
