// vdb_photon — the shape interface: one entry of the scene's "surfaces", as one Embree geometry.
//
// A shape adds itself to the scene's Embree scene (surface_scene.h) and, after Embree found the
// nearest hit in single precision, refines it in double precision along the renderer's own ray
// (exact t and unit normal; a sphere's normal is exact, which refraction needs). Normals point
// to the shape's outside: a sphere's outward, a quad's along edge_u × edge_v, a plane's along
// its `normal`, a mesh's by its winding (counter-clockwise seen from outside).
#pragma once

#include <embree3/rtcore.h>

#include <array>
#include <optional>

#include "core/math.h"
#include "media/affine.h"

namespace vdbp {

class Material;

/// @brief The nearest surface along a ray.
struct SurfaceHit {
    double t = kInfinity;
    Vec3 p;  ///< hit point
    Vec3 n;  ///< unit geometric normal, the shape's outside
    const Material *material = nullptr;
    unsigned surface = 0;  ///< index in the scene's "surfaces"
};

class Shape {
public:
    virtual ~Shape() = default;
    /// Adds the shape to `scene` as one committed geometry; returns its geometry id.
    virtual unsigned attach(RTCDevice device, RTCScene scene) const = 0;
    /// Exact hit of `ray` with primitive `primID`, near Embree's `tApprox`: t and the unit
    /// outward normal. `ng` is Embree's geometric normal, used if the refinement misses.
    virtual void refine(const Ray &ray, unsigned primID, double tApprox, const Vec3 &ng, double &t,
                        Vec3 &n) const = 0;
    /// World bounds; empty for an unbounded shape (a plane).
    virtual Box3 bounds() const = 0;
    virtual const char *typeName() const = 0;
};

/// The affine object-to-world map of an optional row-major 4×4 (identity without one).
inline Affine shapeTransform(const std::optional<std::array<double, 16>> &m) {
    return m ? Affine::fromRowMajor4x4(*m) : Affine();
}
/// Normal of the world surface whose object-space normal is `n`: the inverse transpose of the
/// map, applied with `inverse` (the map's inverse), normalised.
inline Vec3 transformNormal(const Affine &inverse, const Vec3 &n) {
    Vec3 r;
    for (int i = 0; i < 3; ++i)
        r[i] = inverse.m[0][i] * n[0] + inverse.m[1][i] * n[1] + inverse.m[2][i] * n[2];
    return r.unit();
}

}  // namespace vdbp
