#include "photons/surface_photon_map.h"

namespace vdbp {

RGB SurfacePhotonMap::flux(const Vec3 &x, const Vec3 &n, int k, double maxRadius,
                           PhotonMap::Scratch &scratch, double *radius) const {
    if (radius) *radius = 0;
    const PhotonNeighbour *found;
    const size_t count = map_.nearest(x, k, scratch, found);
    if (count < 2) return RGB(0.0);
    // The k-th photon (found[0]) sets the radius and is left out; a cap keeps only those inside it.
    double r2 = double(found[0].dist2);
    const bool capped = maxRadius > 0 && r2 > maxRadius * maxRadius;
    if (capped) r2 = maxRadius * maxRadius;
    if (!(r2 > 0)) return RGB(0.0);
    size_t inside = 0;
    for (size_t i = capped ? 0 : 1; i < count; ++i) inside += !capped || double(found[i].dist2) < r2;
    if (inside == 0) return RGB(0.0);
    const double r = std::sqrt(r2), slab = 0.1 * r;
    const Vec3 rel = x - origin_;
    RGB sum(0.0);
    for (size_t i = capped ? 0 : 1; i < count; ++i) {
        if (capped && !(double(found[i].dist2) < r2)) continue;
        const Photon &p = map_.photons()[found[i].index];
        if (p.direction().dot(n) >= 0) continue;                     // arrived on the other side
        if (std::abs((p.position() - rel).dot(n)) > slab) continue;  // off this surface
        sum += p.flux();
    }
    if (radius) *radius = r;
    return sum / (kPi * r2);
}

}  // namespace vdbp
