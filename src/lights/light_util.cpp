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
