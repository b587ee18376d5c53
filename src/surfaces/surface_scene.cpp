#include "surfaces/surface_scene.h"

#include <mutex>

#include "core/error.h"
#include "surfaces/mesh_shape.h"
#include "surfaces/plane_shape.h"
#include "surfaces/quad_shape.h"
#include "surfaces/sphere_shape.h"

namespace vdbp {

namespace {

std::mutex gErrorMutex;

void embreeError(void *user, RTCError code, const char *what) {
    static_cast<SurfaceScene *>(user)->recordError(int(code), what);
}

std::unique_ptr<Shape> createShape(const SurfaceDesc &d) {
    switch (d.type) {
        case SurfaceDesc::Type::Mesh:
            return std::make_unique<MeshShape>(d);
        case SurfaceDesc::Type::Sphere:
            return std::make_unique<SphereShape>(d);
        case SurfaceDesc::Type::Quad:
            return std::make_unique<QuadShape>(d);
        case SurfaceDesc::Type::Plane:
            return std::make_unique<PlaneShape>(d);
    }
    return nullptr;
}

/// Distance a spawned ray's origin moves off the surface: well above Embree's single-precision
/// error at that distance from the origin.
double spawnOffset(const Vec3 &p) {
    const double m = std::max(std::abs(p.x()), std::max(std::abs(p.y()), std::abs(p.z())));
    return 1e-5 * std::max(1.0, m);
}

RTCRayHit embreeRay(const Ray &ray, double tMax) {
    RTCRayHit rh;
    rh.ray.org_x = float(ray.org.x());
    rh.ray.org_y = float(ray.org.y());
    rh.ray.org_z = float(ray.org.z());
    rh.ray.dir_x = float(ray.dir.x());
    rh.ray.dir_y = float(ray.dir.y());
    rh.ray.dir_z = float(ray.dir.z());
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = tMax < double(std::numeric_limits<float>::max()) ? float(tMax) : INFINITY;
    rh.ray.time = 0.0f;
    rh.ray.mask = ~0u;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    return rh;
}

}  // namespace

void SurfaceScene::recordError(int code, const char *what) {
    std::lock_guard<std::mutex> lock(gErrorMutex);
    if (firstError_.empty())
        firstError_ =
            "Embree error " + std::to_string(code) + ": " + (what ? what : "(no message)");
}

SurfaceScene::SurfaceScene(const std::vector<SurfaceDesc> &surfaces) {
    // Shapes and materials first: bad input is reported before Embree is started.
    for (const SurfaceDesc &d : surfaces) {
        shapes_.push_back(createShape(d));
        materials_.push_back(createMaterial(d.material));
        bounds_.extend(shapes_.back()->bounds());
        if (materials_.back()->kind() != Material::Kind::Occluder) {
            litBounds_.extend(shapes_.back()->bounds());
            unboundedLit_ |= shapes_.back()->bounds().empty();
        }
        hasDiffuse_ |= materials_.back()->kind() == Material::Kind::Diffuse;
        hasSpecular_ |= materials_.back()->kind() == Material::Kind::Specular;
    }

    // The device, its error callback, one scene of every shape.
    device_ = rtcNewDevice(nullptr);
    if (!device_)
        throw Error(kExitRenderFailure, "surfaces: cannot start Embree (error " +
                                            std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
    rtcSetDeviceErrorFunction(device_, embreeError, this);
    scene_ = rtcNewScene(device_);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
    rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
    for (size_t i = 0; i < shapes_.size(); ++i) {
        const unsigned id = shapes_[i]->attach(device_, scene_);
        if (id >= surfaceOfGeometry_.size()) surfaceOfGeometry_.resize(size_t(id) + 1, 0);
        surfaceOfGeometry_[id] = unsigned(i);
        if (!firstError_.empty())
            throw Error(kExitRenderFailure, surfaces[i].keyPath + ": cannot build the " +
                                                shapes_[i]->typeName() +
                                                " in Embree: " + firstError_);
    }
    rtcCommitScene(scene_);
    if (!firstError_.empty())
        throw Error(kExitRenderFailure, "surfaces: cannot build the Embree scene: " + firstError_);
}

SurfaceScene::~SurfaceScene() {
    if (scene_) rtcReleaseScene(scene_);
    if (device_) rtcReleaseDevice(device_);
}

bool SurfaceScene::intersect(const Ray &ray, double tMax, SurfaceHit &hit) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh = embreeRay(ray, tMax);
    rtcIntersect1(scene_, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID || rh.hit.geomID >= surfaceOfGeometry_.size())
        return false;
    const unsigned s = surfaceOfGeometry_[rh.hit.geomID];
    double t;
    Vec3 n;
    shapes_[s]->refine(ray, rh.hit.primID, double(rh.ray.tfar),
                       Vec3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z), t, n);
    if (!(t > 0) || !(t < tMax) || !std::isfinite(n.x())) t = double(rh.ray.tfar);
    hit.t = t;
    hit.p = ray.at(t);
    hit.n = n;
    hit.material = materials_[s].get();
    hit.surface = s;
    return true;
}

bool SurfaceScene::occluded(const Ray &ray, double tMax) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh = embreeRay(ray, tMax);
    rtcOccluded1(scene_, &ctx, &rh.ray);
    return rh.ray.tfar < 0;
}

Ray spawnRay(const SurfaceHit &hit, const Vec3 &dir) {
    const double eps = spawnOffset(hit.p);
    return {hit.p + hit.n * (dir.dot(hit.n) >= 0 ? eps : -eps), dir};
}

}  // namespace vdbp
