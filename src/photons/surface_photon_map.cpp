#include "photons/surface_photon_map.h"

namespace vdbp {

RGB SurfacePhotonMap::flux(const Vec3 &x, const Vec3 &n, int k, double maxRadius,
                           PhotonMap::Scratch &scratch, double *radius) const {
    if (radius) *radius = 0;
    const size_t *idx;
    const float *d2;
    const size_t found = map_.nearest(x, k, scratch, idx, d2);
    if (found < 2) return RGB(0.0);
    // The k-th photon sets the radius and is left out; a cap keeps only those inside it.
    double r2 = double(d2[found - 1]);
    size_t inside = found - 1;
    if (maxRadius > 0 && r2 > maxRadius * maxRadius) {
        r2 = maxRadius * maxRadius;
        inside = 0;
        while (inside < found && double(d2[inside]) < r2) ++inside;
    }
    if (!(r2 > 0) || inside == 0) return RGB(0.0);
    const double r = std::sqrt(r2), slab = 0.1 * r;
    const Vec3 rel = x - origin_;
    RGB sum(0.0);
    for (size_t i = 0; i < inside; ++i) {
        const Photon &p = map_.photons()[idx[i]];
        if (p.direction().dot(n) >= 0) continue;                     // arrived on the other side
        if (std::abs((p.position() - rel).dot(n)) > slab) continue;  // off this surface
        sum += p.flux();
    }
    if (radius) *radius = r;
    return sum / (kPi * r2);
}

}  // namespace vdbp
