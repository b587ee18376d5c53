// vdb_photon — a perfect mirror (no parameters): reflects everything, both faces.
#pragma once

#include "surfaces/material.h"

namespace vdbp {

class MirrorMaterial : public Material {
public:
    Kind kind() const override { return Kind::Specular; }
    bool sample(const Vec3 &dIn, const Vec3 &n, double u1, double u2,
                SurfaceSample &s) const override;
    const char *typeName() const override { return "mirror"; }
};

}  // namespace vdbp
