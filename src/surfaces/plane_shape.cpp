#include "surfaces/plane_shape.h"

#include "surfaces/user_geometry.h"

namespace vdbp {

PlaneShape::PlaneShape(const SurfaceDesc &d) {
    const Affine m = shapeTransform(d.transform);
    point_ = m.apply(d.point);
    normal_ = transformNormal(m.inverse(), d.normal);
}

unsigned PlaneShape::attach(RTCDevice device, RTCScene scene) const {
    return attachUserGeometry(device, scene, this);
}

bool PlaneShape::hitT(const Ray &ray, double tMin, double tMax, double &t, Vec3 &n) const {
    const double denom = ray.dir.dot(normal_);
    if (denom == 0) return false;
    t = (point_ - ray.org).dot(normal_) / denom;
    if (!(t > tMin && t <= tMax)) return false;
    const Vec3 p = ray.at(t) - point_;
    if (std::max(std::abs(p.x()), std::max(std::abs(p.y()), std::abs(p.z()))) > kExtent)
        return false;
    n = normal_;
    return true;
}

Box3 PlaneShape::clippedBounds() const {
    // The square of half-size kExtent around the point, thin along an axis-aligned normal.
    Box3 b;
    for (int i = 0; i < 3; ++i) {
        const double h = std::abs(normal_[i]) > 1.0 - 1e-12 ? 1e-6 * kExtent : kExtent;
        b.lo[i] = point_[i] - h;
        b.hi[i] = point_[i] + h;
    }
    return b;
}

void PlaneShape::refine(const Ray &ray, unsigned, double tApprox, const Vec3 &ng, double &t,
                        Vec3 &n) const {
    if (hitT(ray, -kInfinity, kInfinity, t, n)) return;
    t = tApprox;
    n = ng.unit();
}

}  // namespace vdbp
