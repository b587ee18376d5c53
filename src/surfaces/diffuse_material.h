// vdb_photon — a Lambertian surface.
//
// | key    | type | default | meaning                                       |
// |--------|------|---------|-----------------------------------------------|
// | albedo | RGB  | 0.8     | reflectance, each channel in [0, 1]           |
//
// Two-sided: both faces reflect, each into its own hemisphere. The photon integrator shades it
// by shadow rays (direct light) and the surface caustic and global photon maps; paths and
// photons continue by cosine-weighted sampling with weight = albedo.
#pragma once

#include "surfaces/material.h"

namespace vdbp {

class DiffuseMaterial : public Material {
public:
    explicit DiffuseMaterial(const RGB &albedo) : albedo_(albedo) {}
    Kind kind() const override { return Kind::Diffuse; }
    RGB albedo() const override { return albedo_; }
    bool sample(const Vec3 &dIn, const Vec3 &n, double u1, double u2,
                SurfaceSample &s) const override;
    const char *typeName() const override { return "diffuse"; }

private:
    RGB albedo_;
};

}  // namespace vdbp
