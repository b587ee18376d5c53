// vdb_photon — a surface photon map (Jensen's caustic or global map) and its radiance estimate.
//
// | parameter        | type | default | meaning                                         |
// |------------------|------|---------|-------------------------------------------------|
// | caustic_gather_k | int  | 32      | photons per estimate of the caustic map          |
// | surface_gather_k | int  | 64      | photons per estimate of the global map           |
//
// Photons stored where they met a diffuse surface (photon_tracer.h), indexed by the same
// kd-tree as the volume map (PhotonMap). flux(x, n) = Σ ΔΦ_i / (π r²) over the k nearest
// photons, r the distance to the k-th (left out, as in the volume estimate), counting only the
// photons that arrived on the side `n` faces and lie within 0.1·r of the tangent plane (a disc
// rather than a sphere: photons on a nearby surface at an angle are not counted). A Lambertian
// surface of albedo ρ then reflects L = ρ/π · flux.
#pragma once

#include "photons/photon_map.h"

namespace vdbp {

class SurfacePhotonMap {
public:
    SurfacePhotonMap() = default;
    /// Takes the photons, whose positions are relative to `origin` (photonOrigin()).
    SurfacePhotonMap(std::vector<Photon> photons, const Vec3 &origin)
        : map_(std::move(photons), origin), origin_(origin) {}

    size_t size() const { return map_.size(); }
    size_t memoryBytes() const { return map_.memoryBytes(); }
    /// Incident flux per unit area at x on the side the unit normal `n` points to (W/m²).
    /// Writes the gather radius to `radius` (0 when nothing was found).
    RGB flux(const Vec3 &x, const Vec3 &n, int k, double maxRadius, PhotonMap::Scratch &scratch,
             double *radius = nullptr) const;

private:
    PhotonMap map_;
    Vec3 origin_{0, 0, 0};
};

}  // namespace vdbp
