// vdb_photon — triangle geometry shared by quads and meshes: Embree's native triangles, refined
// in double precision.
#pragma once

#include "surfaces/shape.h"

#include <cstdint>
#include <vector>

namespace vdbp {

/// @brief World-space triangles: vertices and three indices per triangle.
struct TriangleSoup {
    std::vector<Vec3> vertices;
    std::vector<uint32_t> indices;
    size_t triangles() const { return indices.size() / 3; }
    Box3 bounds() const;
    /// Adds them to `scene` as one Embree triangle geometry; returns its id.
    unsigned attach(RTCDevice device, RTCScene scene) const;
    /// Exact hit of `ray` with triangle `prim`'s plane (t) and its unit normal, by the
    /// winding; falls back to tApprox and ng for a degenerate triangle.
    void refine(const Ray &ray, unsigned prim, double tApprox, const Vec3 &ng, double &t,
                Vec3 &n) const;
};

}  // namespace vdbp
