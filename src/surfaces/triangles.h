// vdb_photon — triangle geometry shared by quads and meshes: Embree's native triangles, refined
// in double precision.
#pragma once

#include <cstdint>
#include <vector>

#include "surfaces/shape.h"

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

/// @brief A shape made of triangles (quads, meshes): Embree's native triangles, refined in
/// double precision; subclasses fill `tris_`.
class TriangleShape : public Shape {
public:
    unsigned attach(RTCDevice device, RTCScene scene) const override {
        return tris_.attach(device, scene);
    }
    void refine(const Ray &ray, unsigned primID, double tApprox, const Vec3 &ng, double &t,
                Vec3 &n) const override {
        tris_.refine(ray, primID, tApprox, ng, t, n);
    }
    Box3 bounds() const override { return tris_.bounds(); }
    size_t triangles() const { return tris_.triangles(); }

protected:
    TriangleSoup tris_;
};

}  // namespace vdbp
