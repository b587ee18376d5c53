// vdb_photon — surfaces (src/surfaces/): Embree queries refined in double precision, the
// materials' sampling, mesh files through assimp, and the scene format's errors.
#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"
#include "scene/scene_loader.h"
#include "support/test_scenes.h"
#include "surfaces/dielectric_material.h"
#include "surfaces/surface_scene.h"

namespace vdbp::test {
namespace {

SurfaceDesc sphereDesc(const Vec3 &c, double r) {
    SurfaceDesc s;
    s.type = SurfaceDesc::Type::Sphere;
    s.center = c;
    s.radius = r;
    s.keyPath = "surfaces[0]";
    return s;
}

TEST(SurfaceScene, SphereHitIsExactAndTransformed) {
    SurfaceDesc s = sphereDesc(Vec3(0, 0, 0), 1.0);
    // Scale 2 in x, then move by (10, 0, 0): an ellipsoid with semi-axes 2, 1, 1.
    s.transform = std::array<double, 16>{2, 0, 0, 10, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    const SurfaceScene scene({s});
    SurfaceHit hit;
    ASSERT_TRUE(scene.intersect({Vec3(0, 0, 0), Vec3(1, 0, 0)}, kInfinity, hit));
    EXPECT_NEAR(hit.t, 8.0, 1e-12);
    EXPECT_NEAR(hit.n.x(), -1.0, 1e-12);
    // An oblique ray through the sphere's surface at (10 + 2cos a, sin a, 0): the normal is the
    // inverse transpose of the object normal, (cos a / 2, sin a, 0) normalised.
    const double a = 0.7;
    const Vec3 target(10 + 2 * std::cos(a), std::sin(a), 0), org(20, 5, 0);
    const Vec3 dir = (target - org).unit();
    ASSERT_TRUE(scene.intersect({org, dir}, kInfinity, hit));
    EXPECT_NEAR((hit.p - target).length(), 0.0, 1e-9);
    const Vec3 expected = Vec3(std::cos(a) / 2, std::sin(a), 0).unit();
    EXPECT_NEAR((hit.n - expected).length(), 0.0, 1e-9);
    EXPECT_FALSE(scene.intersect({org, dir}, 0.5 * (target - org).length(), hit)) << "tMax";
    EXPECT_TRUE(scene.occluded({Vec3(0, 0, 0), Vec3(1, 0, 0)}, 100));
    EXPECT_FALSE(scene.occluded({Vec3(0, 0, 0), Vec3(1, 0, 0)}, 7.9));
    EXPECT_FALSE(scene.occluded({Vec3(0, 0, 0), Vec3(-1, 0, 0)}, kInfinity));
}

TEST(SurfaceScene, QuadIsTwoSidedAndPlaneIsUnbounded) {
    SurfaceDesc q;
    q.type = SurfaceDesc::Type::Quad;
    q.corner = Vec3(-1, 0, -1);
    q.edgeU = Vec3(2, 0, 0);
    q.edgeV = Vec3(0, 0, 2);
    SurfaceDesc p;
    p.type = SurfaceDesc::Type::Plane;
    p.point = Vec3(0, -5, 0);
    p.normal = Vec3(0, 1, 0);
    const SurfaceScene scene({q, p});
    SurfaceHit hit;
    ASSERT_TRUE(scene.intersect({Vec3(0.3, 2, 0.2), Vec3(0, -1, 0)}, kInfinity, hit));
    EXPECT_EQ(hit.surface, 0u);
    EXPECT_NEAR(hit.t, 2.0, 1e-12);
    ASSERT_TRUE(scene.intersect({Vec3(0.3, -2, 0.2), Vec3(0, 1, 0)}, kInfinity, hit));
    EXPECT_EQ(hit.surface, 0u) << "two-sided";
    ASSERT_TRUE(scene.intersect({Vec3(1.5, 2, 0), Vec3(0, -1, 0)}, kInfinity, hit));
    EXPECT_EQ(hit.surface, 1u) << "beside the quad: the plane";
    EXPECT_NEAR(hit.t, 7.0, 1e-12);
    ASSERT_TRUE(scene.intersect({Vec3(1e4, 0, 3e4), Vec3(0, -1, 0)}, kInfinity, hit));
    EXPECT_NEAR(hit.t, 5.0, 1e-9);
    EXPECT_TRUE(scene.bounds().contains(Vec3(0, 0, 0)));
    EXPECT_FALSE(scene.bounds().contains(Vec3(0, -5, 0))) << "planes are left out of the bounds";
    // A ray spawned from the hit does not hit the same surface again.
    ASSERT_TRUE(scene.intersect({Vec3(0.3, 2, 0.2), Vec3(0, -1, 0)}, kInfinity, hit));
    SurfaceHit next;
    ASSERT_TRUE(scene.intersect(spawnRay(hit, Vec3(0, -1, 0)), kInfinity, next));
    EXPECT_EQ(next.surface, 1u);
}

TEST(SurfaceScene, ObjAndPlyMeshesLoadThroughAssimp) {
    TempDir dir;
    // A unit square of two triangles at y = 1, wound so that the normal points down.
    std::ofstream(dir.file("square.obj"))
        << "v 0 1 0\nv 1 1 0\nv 1 1 1\nv 0 1 1\nf 1 2 3\nf 1 3 4\n";
    std::ofstream(dir.file("square.ply"))
        << "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
           "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
           "0 1 0\n1 1 0\n1 1 1\n0 1 1\n4 0 1 2 3\n";
    for (const char *name : {"square.obj", "square.ply"}) {
        SurfaceDesc m;
        m.type = SurfaceDesc::Type::Mesh;
        m.file = dir.file(name);
        m.keyPath = "surfaces[0]";
        // Moved up by 1: the square lies at y = 2.
        m.transform = std::array<double, 16>{1, 0, 0, 0, 0, 1, 0, 1, 0, 0, 1, 0, 0, 0, 0, 1};
        const SurfaceScene scene({m});
        SurfaceHit hit;
        ASSERT_TRUE(scene.intersect({Vec3(0.25, 0, 0.6), Vec3(0, 1, 0)}, kInfinity, hit)) << name;
        EXPECT_NEAR(hit.t, 2.0, 1e-9) << name;
        EXPECT_NEAR(std::abs(hit.n.y()), 1.0, 1e-12) << name;
        EXPECT_FALSE(scene.intersect({Vec3(1.25, 0, 0.6), Vec3(0, 1, 0)}, kInfinity, hit)) << name;
    }
    SurfaceDesc bad;
    bad.type = SurfaceDesc::Type::Mesh;
    bad.file = dir.file("missing.obj");
    bad.keyPath = "surfaces[2]";
    try {
        SurfaceScene scene({bad});
        ADD_FAILURE() << "a missing mesh must throw";
    } catch (const Error &e) {
        EXPECT_EQ(e.code(), kExitBadInput);
        EXPECT_NE(std::string(e.what()).find("surfaces[2].file"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("missing.obj"), std::string::npos) << e.what();
    }
    std::ofstream(dir.file("garbage.obj")) << "this is not a mesh\n";
    bad.file = dir.file("garbage.obj");
    EXPECT_THROW(SurfaceScene({bad}), Error);
}

TEST(Materials, DielectricFresnelAndSnell) {
    EXPECT_NEAR(DielectricMaterial::fresnel(1.0, 1.5), 0.04, 1e-12);
    EXPECT_NEAR(DielectricMaterial::fresnel(1.0, 1.0 / 1.5), 0.04, 1e-12);
    EXPECT_EQ(DielectricMaterial::fresnel(0.1, 1.0 / 1.5), 1.0) << "total internal reflection";
    const DielectricMaterial glass(1.5);
    // Refraction at 45°: sinθ_t = sin 45° / 1.5; the radiance scale is 1/η².
    const Vec3 d = Vec3(1, -1, 0).unit(), n(0, 1, 0);
    SurfaceSample s;
    ASSERT_TRUE(glass.sample(d, n, 0.99, 0.5, s));
    EXPECT_TRUE(s.transmitted);
    EXPECT_NEAR(s.dir.x(), std::sin(kPi / 4) / 1.5, 1e-12);
    EXPECT_LT(s.dir.y(), 0);
    EXPECT_NEAR(s.radianceScale, 1.0 / 2.25, 1e-12);
    ASSERT_TRUE(glass.sample(d, n, 0.0, 0.5, s));
    EXPECT_FALSE(s.transmitted);
    EXPECT_NEAR((s.dir - Vec3(1, 1, 0).unit()).length(), 0.0, 1e-12);
    // Reflection probability over many samples equals F.
    int reflected = 0;
    for (int i = 0; i < 10000; ++i) {
        glass.sample(d, n, (i + 0.5) / 10000, 0.5, s);
        reflected += !s.transmitted;
    }
    EXPECT_NEAR(reflected / 10000.0, DielectricMaterial::fresnel(std::sqrt(0.5), 1.5), 2e-4);
}

// ---------------------------------------------------------------------------------------------
// The scene format
// ---------------------------------------------------------------------------------------------

std::string sceneError(const std::string &surfaces) {
    const std::string text = "{\"surfaces\": " + surfaces + "}";
    try {
        parseScene(nlohmann::json::parse(text), "", "scene.json", 1);
    } catch (const Error &e) {
        EXPECT_EQ(e.code(), kExitBadInput);
        return e.what();
    }
    ADD_FAILURE() << "expected an error for " << surfaces;
    return "";
}

TEST(SurfaceFormat, ParsesEveryShapeAndMaterial) {
    const std::string text = R"({"surfaces": [
        {"type": "sphere", "center": [1, 2, 3], "radius": 0.5, "material": {"type": "dielectric", "ior": 1.33}},
        {"type": "quad", "corner": [0, 0, 0], "edge_u": [1, 0, 0], "edge_v": [0, 1, 0], "material": {"type": "occluder"}},
        {"type": "plane", "point": [0, -1, 0], "normal": [0, 2, 0], "material": {"type": "diffuse", "albedo": [0.2, 0.3, 0.4]}},
        {"type": "mesh", "file": "glass.obj", "transform": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1], "material": {"type": "mirror"}}
    ], "render": {"caustic_gather_k": 20, "surface_gather_k": 50}})";
    const SceneDesc d = parseScene(nlohmann::json::parse(text), "/scenes", "scene.json", 1);
    ASSERT_EQ(d.surfaces.size(), 4u);
    EXPECT_EQ(d.surfaces[0].type, SurfaceDesc::Type::Sphere);
    EXPECT_EQ(d.surfaces[0].material.ior, 1.33);
    EXPECT_EQ(d.surfaces[1].material.type, MaterialDesc::Type::Occluder);
    EXPECT_NEAR(d.surfaces[2].normal.y(), 1.0, 1e-15) << "normalised";
    EXPECT_EQ(d.surfaces[2].material.albedo.b, 0.4);
    EXPECT_EQ(d.surfaces[3].file, "/scenes/glass.obj");
    EXPECT_TRUE(d.surfaces[3].transform.has_value());
    EXPECT_EQ(d.render.causticGatherK, 20);
    EXPECT_EQ(d.render.surfaceGatherK, 50);
}

TEST(SurfaceFormat, ErrorsNameTheKey) {
    EXPECT_NE(sceneError(R"([{"type": "sphere"}])").find("surfaces[0].material: is required"),
              std::string::npos);
    EXPECT_NE(sceneError(R"([{"type": "cube", "material": {"type": "diffuse"}}])")
                  .find("surfaces[0].type"),
              std::string::npos);
    EXPECT_NE(sceneError(R"([{"type": "sphere", "radius": -1, "material": {"type": "mirror"}}])")
                  .find("surfaces[0].radius"),
              std::string::npos);
    const std::string typo =
        sceneError(R"([{"type": "sphere", "radious": 1, "material": {"type": "mirror"}}])");
    EXPECT_NE(typo.find("surfaces[0].radious: unknown key in a sphere surface"), std::string::npos)
        << typo;
    EXPECT_NE(typo.find("radius"), std::string::npos) << "did you mean";
    EXPECT_NE(sceneError(R"([{"type": "plane", "material": {"type": "glass"}}])")
                  .find("surfaces[0].material.type"),
              std::string::npos);
    EXPECT_NE(sceneError(R"([{"type": "plane", "material": {"type": "diffuse", "albedo": 1.5}}])")
                  .find("surfaces[0].material.albedo"),
              std::string::npos);
    EXPECT_NE(sceneError(R"([{"type": "plane", "material": {"type": "dielectric", "ior": 0.5}}])")
                  .find("surfaces[0].material.ior"),
              std::string::npos);
    EXPECT_NE(sceneError(R"([{"type": "plane", "material": {"type": "mirror", "ior": 1.5}}])")
                  .find("surfaces[0].material.ior: unknown key in a mirror material"),
              std::string::npos);
    EXPECT_NE(
        sceneError(
            R"([{"type": "quad", "edge_u": [1, 0, 0], "edge_v": [2, 0, 0], "material": {"type": "occluder"}}])")
            .find("surfaces[0].edge_v: must not be parallel"),
        std::string::npos);
    EXPECT_NE(sceneError(R"([{"type": "mesh", "material": {"type": "occluder"}}])")
                  .find("surfaces[0].file"),
              std::string::npos);
    EXPECT_NE(
        sceneError(R"([{"type": "plane", "normal": [0, 0, 0], "material": {"type": "occluder"}}])")
            .find("surfaces[0].normal"),
        std::string::npos);
    EXPECT_NE(
        sceneError(R"([{"type": "sphere", "transform": [1, 2], "material": {"type": "occluder"}}])")
            .find("surfaces[0].transform"),
        std::string::npos);
}

}  // namespace
}  // namespace vdbp::test
