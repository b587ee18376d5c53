#include "surfaces/sphere_shape.h"

#include "surfaces/user_geometry.h"

namespace vdbp {

SphereShape::SphereShape(const SurfaceDesc &d)
    : center_(d.center),
      radius_(d.radius),
      toWorld_(shapeTransform(d.transform)),
      toObject_(toWorld_.inverse()) {
    for (int i = 0; i < 8; ++i) {
        const Vec3 c = center_ + Vec3(i & 1 ? radius_ : -radius_, i & 2 ? radius_ : -radius_,
                                      i & 4 ? radius_ : -radius_);
        bounds_.extend(toWorld_.apply(c));
    }
}

unsigned SphereShape::attach(RTCDevice device, RTCScene scene) const {
    return attachUserGeometry(device, scene, this);
}

bool SphereShape::hitT(const Ray &ray, double tMin, double tMax, double &t, Vec3 &n) const {
    // |o + t·d − c|² = r² in object space; the parameter t is the world ray's.
    const Vec3 o = toObject_.apply(ray.org) - center_, d = toObject_.applyVector(ray.dir);
    const double a = d.dot(d), b = o.dot(d), c = o.dot(o) - radius_ * radius_;
    const double disc = b * b - a * c;
    if (!(disc >= 0) || !(a > 0)) return false;
    // Stable roots: q = −(b + sign(b)·√disc); t = q/a and c/q.
    const double q = -(b + std::copysign(std::sqrt(disc), b));
    double t0 = q / a, t1 = q != 0 ? c / q : t0;
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > tMin && t0 <= tMax)
        t = t0;
    else if (t1 > tMin && t1 <= tMax)
        t = t1;
    else
        return false;
    n = transformNormal(toObject_, o + d * t);
    return true;
}

void SphereShape::refine(const Ray &ray, unsigned, double tApprox, const Vec3 &ng, double &t,
                         Vec3 &n) const {
    // Embree's float hit is within a few ulps: search a small window around it in double.
    const double w = 1e-4 * std::max(1.0, std::abs(tApprox)) + 1e-4 * radius_;
    if (hitT(ray, tApprox - w, tApprox + w, t, n)) return;
    t = tApprox;
    n = ng.unit();
}

}  // namespace vdbp
