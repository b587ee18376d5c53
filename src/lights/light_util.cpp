#include "lights/light.h"

#include "lights/directional_light.h"
#include "lights/environment_light.h"
#include "lights/point_light.h"
#include "lights/quad_light.h"
#include "lights/spot_light.h"

namespace vdbp {

Vec3 uniformSphere(double u1, double u2) {
    const double z = 1.0 - 2.0 * u1;
    const double r = safeSqrt(1.0 - z * z);
    const double phi = 2.0 * kPi * u2;
    return {r * std::cos(phi), r * std::sin(phi), z};
}

Ray diskPhotonRay(const Vec3 &center, double radius, const Vec3 &dir, double u1, double u2) {
    Vec3 s, t;
    coordinateSystem(dir, s, t);
    const double r = radius * std::sqrt(u1);
    const double phi = 2.0 * kPi * u2;
    const Vec3 o = center + s * (r * std::cos(phi)) + t * (r * std::sin(phi)) - dir * (radius * 1.001);
    return {o, dir};
}

bool aimable(const Box3 &bounds) {
    if (bounds.empty()) return false;
    for (int i = 0; i < 3; ++i)
        if (!std::isfinite(bounds.lo[i]) || !std::isfinite(bounds.hi[i])) return false;
    return true;
}

DirectionCone coneTowards(const Vec3 &from, const Box3 &box) {
    DirectionCone best;
    if (!aimable(box) || box.contains(from)) return best;
    Vec3 corner[8], mean(0, 0, 0), outside(0, 0, 0);
    for (int k = 0; k < 8; ++k) {
        const Vec3 c(k & 1 ? box.hi.x() : box.lo.x(), k & 2 ? box.hi.y() : box.lo.y(),
                     k & 4 ? box.hi.z() : box.lo.z());
        corner[k] = (c - from).unit();
        mean += corner[k];
    }
    for (int i = 0; i < 3; ++i)
        outside[i] = from[i] < box.lo[i] ? 1.0 : from[i] > box.hi[i] ? -1.0 : 0.0;
    for (Vec3 axis : {box.center() - from, mean, outside}) {
        const double len = axis.length();
        if (!(len > 0)) continue;
        axis /= len;
        double cosHalf = 1;
        for (const Vec3 &c : corner) cosHalf = std::min(cosHalf, c.dot(axis));
        // A hair wider than the corners, so that rounding never leaves one outside.
        cosHalf -= 1e-9;
        if (cosHalf > 0 && cosHalf > best.cosHalf) best = {axis, cosHalf};
    }
    return best;
}

double angleBetween(const Vec3 &a, const Vec3 &b) {
    return 2.0 * std::atan2((a - b).length(), (a + b).length());
}

std::unique_ptr<Light> createLight(const LightDesc &d) {
    switch (d.type) {
    case LightDesc::Type::Directional: return std::make_unique<DirectionalLight>(d);
    case LightDesc::Type::Point: return std::make_unique<PointLight>(d);
    case LightDesc::Type::Spot: return std::make_unique<SpotLight>(d);
    case LightDesc::Type::Quad: return std::make_unique<QuadLight>(d);
    case LightDesc::Type::Environment: return std::make_unique<EnvironmentLight>(d);
    }
    return nullptr;
}

bool hasNonEnvironmentLight(const std::vector<std::unique_ptr<Light>> &lights) {
    for (const auto &l : lights)
        if (!l->isEnvironment()) return true;
    return false;
}

}  // namespace vdbp
