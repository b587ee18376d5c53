// vdb_photon — a smooth dielectric interface (glass, water): Fresnel reflection and refraction.
//
// | key | type   | default | meaning                                                   |
// |-----|--------|---------|-----------------------------------------------------------|
// | ior | number | 1.5     | index of refraction on the inside (the normal's back side); outside is
// 1 |
//
// The exact unpolarised Fresnel reflectance F chooses reflection (probability F) or refraction
// (1 − F), so the weight is 1 either way and no energy is lost or made (total internal
// reflection reflects always). Camera rays and paths carry radiance, which scales by
// (η_i/η_t)² through a refraction (SurfaceSample::radianceScale); photons carry flux, which
// does not. The inside is the side the normal points away from, so a closed mesh must be wound
// with outward normals (a sphere's are exact).
#pragma once

#include "surfaces/material.h"

namespace vdbp {

class DielectricMaterial : public Material {
public:
    explicit DielectricMaterial(double ior) : ior_(ior) {}
    Kind kind() const override { return Kind::Specular; }
    bool sample(const Vec3 &dIn, const Vec3 &n, double u1, double u2,
                SurfaceSample &s) const override;
    const char *typeName() const override { return "dielectric"; }
    /// Unpolarised Fresnel reflectance for cosθ_i ≥ 0 and η = η_t/η_i (1 under total
    /// internal reflection).
    static double fresnel(double cosI, double eta);

private:
    double ior_;
};

}  // namespace vdbp
