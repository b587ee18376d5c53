#include "surfaces/diffuse_material.h"

#include "media/phase_hg.h"

namespace vdbp {

bool DiffuseMaterial::sample(const Vec3 &dIn, const Vec3 &n, double u1, double u2,
                             SurfaceSample &s) const {
    // Cosine-weighted about the normal of the side the ray came from: weight = albedo.
    const Vec3 side = dIn.dot(n) < 0 ? n : -n;
    s.dir = directionAround(side, std::sqrt(u1), u2);
    s.weight = albedo_;
    s.radianceScale = 1.0;
    s.transmitted = false;
    return !albedo_.isBlack();
}

}  // namespace vdbp
