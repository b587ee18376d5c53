#include "surfaces/mirror_material.h"

namespace vdbp {

bool MirrorMaterial::sample(const Vec3 &dIn, const Vec3 &n, double, double,
                            SurfaceSample &s) const {
    s.dir = reflect(dIn, n).unit();
    s.weight = RGB(1.0);
    s.radianceScale = 1.0;
    s.transmitted = false;
    return true;
}

}  // namespace vdbp
