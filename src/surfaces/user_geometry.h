// vdb_photon — analytic shapes as Embree user geometry (one primitive each).
//
// attachUserGeometry(device, scene, shape) registers Embree callbacks that call
//     bool S::hitT(const Ray &ray, double tMin, double tMax, double &t, Vec3 &n) const
//     Box3 S::bounds() const   (finite: an unbounded shape gives its clipped box)
// in double precision. The renderer only calls rtcIntersect1 / rtcOccluded1, so the callbacks
// see one ray at a time (N = 1).
#pragma once

#include <cmath>

#include "surfaces/shape.h"

namespace vdbp {

namespace detail {
template <class S>
void userBounds(const RTCBoundsFunctionArguments *args) {
    const Box3 b = static_cast<const S *>(args->geometryUserPtr)->clippedBounds();
    RTCBounds &o = *args->bounds_o;
    o.lower_x = std::nextafter(float(b.lo.x()), -INFINITY);
    o.lower_y = std::nextafter(float(b.lo.y()), -INFINITY);
    o.lower_z = std::nextafter(float(b.lo.z()), -INFINITY);
    o.upper_x = std::nextafter(float(b.hi.x()), INFINITY);
    o.upper_y = std::nextafter(float(b.hi.y()), INFINITY);
    o.upper_z = std::nextafter(float(b.hi.z()), INFINITY);
}

inline Ray rayOf(const RTCRay &r) {
    return {Vec3(r.org_x, r.org_y, r.org_z), Vec3(r.dir_x, r.dir_y, r.dir_z)};
}

template <class S>
void userIntersect(const RTCIntersectFunctionNArguments *args) {
    if (args->N != 1 || !args->valid[0]) return;
    RTCRayHit &rh = *reinterpret_cast<RTCRayHit *>(args->rayhit);
    double t;
    Vec3 n;
    if (!static_cast<const S *>(args->geometryUserPtr)
             ->hitT(rayOf(rh.ray), rh.ray.tnear, rh.ray.tfar, t, n))
        return;
    rh.ray.tfar = float(t);
    rh.hit.Ng_x = float(n.x());
    rh.hit.Ng_y = float(n.y());
    rh.hit.Ng_z = float(n.z());
    rh.hit.u = rh.hit.v = 0;
    rh.hit.primID = args->primID;
    rh.hit.geomID = args->geomID;
    rh.hit.instID[0] = args->context->instID[0];
}

template <class S>
void userOccluded(const RTCOccludedFunctionNArguments *args) {
    if (args->N != 1 || !args->valid[0]) return;
    RTCRay &r = *reinterpret_cast<RTCRay *>(args->ray);
    double t;
    Vec3 n;
    if (static_cast<const S *>(args->geometryUserPtr)->hitT(rayOf(r), r.tnear, r.tfar, t, n))
        r.tfar = -INFINITY;  // Embree's mark for "occluded"
}
}  // namespace detail

template <class S>
unsigned attachUserGeometry(RTCDevice device, RTCScene scene, const S *shape) {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(g, 1);
    rtcSetGeometryUserData(g, const_cast<S *>(shape));
    rtcSetGeometryBoundsFunction(g, detail::userBounds<S>, nullptr);
    rtcSetGeometryIntersectFunction(g, detail::userIntersect<S>);
    rtcSetGeometryOccludedFunction(g, detail::userOccluded<S>);
    rtcCommitGeometry(g);
    const unsigned id = rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
    return id;
}

}  // namespace vdbp
