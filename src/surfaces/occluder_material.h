// vdb_photon — an occluder (no parameters): black, stops every ray, path and photon. For
// windows, blinds and flags that cast shadows and god rays without being seen lit.
#pragma once

#include "surfaces/material.h"

namespace vdbp {

class OccluderMaterial : public Material {
public:
    Kind kind() const override { return Kind::Occluder; }
    bool sample(const Vec3 &dIn, const Vec3 &n, double u1, double u2,
                SurfaceSample &s) const override;
    const char *typeName() const override { return "occluder"; }
};

}  // namespace vdbp
