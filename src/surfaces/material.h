// vdb_photon — the surface material interface: what happens to light (or a camera path, or a
// photon) where a ray meets a surface.
//
// Directions are directions of travel, as in media/phase_hg.h: a ray travelling along `dIn`
// hits a surface whose geometric normal is `n` (unit, the shape's outward side; the material
// decides which side the ray is on) and leaves along SurfaceSample::dir.
//
// Three kinds: Diffuse (Lambertian: shaded by shadow rays and the surface photon maps, paths
// and photons continue by cosine sampling), Specular (a delta BSDF: mirror, dielectric — camera
// rays, paths and photons follow it), Occluder (black: stops light, paths and photons).
#pragma once

#include <memory>

#include "core/math.h"
#include "surfaces/surface_desc.h"

namespace vdbp {

/// @brief One sampled continuation at a surface.
struct SurfaceSample {
    Vec3 dir;         ///< new direction of travel, unit
    RGB weight{1.0};  ///< f·|cos|/pdf (flux or importance weight)
    /// Extra factor for radiance carried by camera rays and paths: (η_i/η_t)² after a
    /// refraction (radiance is not conserved across an interface; flux is), else 1.
    double radianceScale = 1.0;
    bool transmitted = false;  ///< went through the surface (refraction)
};

class Material {
public:
    enum class Kind { Diffuse, Specular, Occluder };
    virtual ~Material() = default;
    virtual Kind kind() const = 0;
    /// Lambertian reflectance (diffuse materials; 0 for the others).
    virtual RGB albedo() const { return RGB(0.0); }
    /// Samples the continuation of a ray travelling along `dIn` at a surface with normal `n`
    /// from the uniform numbers u1, u2 (u1 chooses reflection or refraction). False: absorbed.
    virtual bool sample(const Vec3 &dIn, const Vec3 &n, double u1, double u2,
                        SurfaceSample &s) const = 0;
    virtual const char *typeName() const = 0;
};

/// Builds the material described by `d`.
std::unique_ptr<Material> createMaterial(const MaterialDesc &d);

/// Mirror reflection of the travel direction d about the normal n.
inline Vec3 reflect(const Vec3 &d, const Vec3 &n) {
    return d - n * (2.0 * d.dot(n));
}

}  // namespace vdbp
