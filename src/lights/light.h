// vdb_photon — the light interface: sampled by shadow rays in pass 2 and by the path tracer,
// emitting photons in pass 1.
//
// Directions: `wi` points from the shading point towards the light; photon rays carry the
// direction the light travels.
//
// Aiming (pass 1): prepare() gives each light the bounds of what its photons must reach (the media
// and the bounded surfaces that are not occluders, scene.cpp). A light emits only towards them: a
// point light into a cone that holds their box (coneTowards), a spot light into that cone or its
// own, whichever is smaller, a quad from each of its points into the cone towards the box, distant
// lights from a disk covering the box's bounding sphere. Photons that could reach the bounds keep
// exactly the power they carried before (each light's weight is its radiance or intensity over the
// pdf of what it samples), so the power carried into the bounds does not change; power() is what is
// emitted towards them, and the tracer shares the photons out by it.
#pragma once

#include "core/rng.h"
#include "media/phase_hg.h"
#include "lights/light_desc.h"

#include <memory>
#include <vector>

namespace vdbp {

/// @brief Incident light at a point from one light sample.
struct LiSample {
    Vec3 wi;             ///< towards the light, unit
    double dist = 0;     ///< to the light sample (kInfinity for directional / environment)
    RGB Li;              ///< incident radiance (delta lights: irradiance or I/r²)
    double pdf = 1;      ///< solid-angle pdf of wi (1 for delta lights)
    bool phaseSampled = false; ///< wi was drawn from the phase function: Li is the whole weight
};

/// @brief One photon leaving a light: its ray and the power it carries (an unbiased estimate
/// of the light's total power; the tracer divides by the photon count).
struct PhotonEmission {
    Ray ray;
    RGB power;
};

/// @brief The uniforms in [0, 1) a light turns into one photon, as two pairs (each light's
/// emitPhotonAt maps a pair to where on the light or to which way; lights that need one pair use
/// the first). Pass 1 takes them from a low-discrepancy sequence (photons/emission_sequence.h),
/// whose pairs (u[0], u[1]) and (u[2], u[3]) are each evenly spread.
struct EmissionSample {
    double u[4];
};

class Light {
public:
    virtual ~Light() = default;
    /// Prepare with the bounds of everything the light's photons must reach (see the file
    /// comment). Empty or unbounded bounds (a plane that is not an occluder) make a light at a
    /// finite distance emit into every direction it has.
    virtual void prepare(const Box3 &bounds) = 0;
    /// Sample incident light at p. dOut is the direction the scattered light leaves p in
    /// (towards the viewer) and `phase` the phase function there, for phase-sampled lights.
    /// Returns false when the sample carries no light.
    virtual bool sampleLi(const Vec3 &p, const Vec3 &dOut, const PhaseMix &phase, Rng &rng,
                          LiSample &s) const = 0;
    /// Power emitted towards prepare()'s bounds, W (RGB): the mean power of emitPhotonAt's
    /// photons, by which the photon tracer shares its photons out among the lights.
    virtual RGB power() const = 0;
    /// The light arriving at p from all directions, unshadowed: its fluence rate there (W/m²,
    /// the channels' mean), exact for point, spot, directional and environment lights and an
    /// estimate for quads. Integrator::directLightOne picks a light in proportion to it. 0 only
    /// where sampleLi can bring p no light at all (outside a spot's cone, behind a quad).
    virtual double fluenceAt(const Vec3 &p) const = 0;
    /// One photon from the uniforms `s`.
    virtual PhotonEmission emitPhotonAt(const EmissionSample &s) const = 0;
    /// One photon from four draws of `rng`.
    PhotonEmission emitPhoton(Rng &rng) const {
        EmissionSample s;
        for (double &u : s.u) u = rng.uniform();
        return emitPhotonAt(s);
    }
    /// Camera rays: radiance seen along `ray` if it hits the light before tMax (quad lights).
    virtual bool intersect(const Ray &ray, double tMax, double &t, RGB &L) const {
        (void)ray; (void)tMax; (void)t; (void)L;
        return false;
    }
    /// Radiance of rays escaping the scene towards `dir` (environment lights).
    virtual RGB escapedRadiance(const Vec3 &dir) const { (void)dir; return RGB(0.0); }
    /// Rays that reach the light through a mirror or glass (after a specular surface, which
    /// shadow rays cannot see through): like intersect() and escapedRadiance(), but whatever
    /// `visible` says, since they carry the light's caustics.
    virtual bool intersectSpecular(const Ray &ray, double tMax, double &t, RGB &L) const {
        return intersect(ray, tMax, t, L);
    }
    virtual RGB escapedSpecular(const Vec3 &dir) const { return escapedRadiance(dir); }
    /// Radiance that a phase-sampled direction which escapes the scene receives from this light,
    /// whatever `visible` says: what sampleLi estimates for a light it samples through the phase
    /// function (`LiSample::phaseSampled`: the environment), 0 for the others. The path tracer
    /// adds it to scattered rays that escape, weighted by multiple importance sampling.
    virtual RGB phaseSampledRadiance(const Vec3 &dir) const { (void)dir; return RGB(0.0); }
    virtual const char *typeName() const = 0;
    /// Soft, scene-surrounding light (the environment): the photon integrator may leave it to
    /// the photon map entirely (render.environment_direct = "photons").
    virtual bool isEnvironment() const { return false; }
    /// Light from infinitely far away (directional, environment): its photons start on a disk
    /// covering prepare()'s bounds, and must start farther out when surfaces lie beyond them.
    virtual bool isDistant() const { return false; }
    /// The one direction all of this light's rays travel (a directional light), for the shadow
    /// cache (media/shadow_cache.h); false for every other light.
    virtual bool parallelDirection(Vec3 &travel) const { (void)travel; return false; }
};

/// Builds the light described by `d`.
std::unique_ptr<Light> createLight(const LightDesc &d);

/// Whether any of `lights` is not an environment light (RenderSettings::environmentByPhotonsOn).
bool hasNonEnvironmentLight(const std::vector<std::unique_ptr<Light>> &lights);

/// A disk of radius `radius` perpendicular to `dir`, centred on `center` and moved back by
/// `radius` along -dir: where directional and environment photons start, at the point (u1, u2)
/// of the unit square mapped to the disk.
Ray diskPhotonRay(const Vec3 &center, double radius, const Vec3 &dir, double u1, double u2);
/// Uniform direction on the sphere.
Vec3 uniformSphere(double u1, double u2);

/// Whether prepare()'s bounds give a light something to aim at (not empty, finite).
bool aimable(const Box3 &bounds);

/// @brief A cone of directions about a unit axis, sampled uniformly.
struct DirectionCone {
    Vec3 axis{0, 0, 1};
    double cosHalf = -1;  ///< cosine of the half-angle; −1 holds every direction
    bool everywhere() const { return cosHalf <= -1; }
    double solidAngle() const { return 2.0 * kPi * (1.0 - cosHalf); }
    bool contains(const Vec3 &dir) const { return cosHalf <= -1 || dir.dot(axis) >= cosHalf; }
    /// Uniform within the cone (pdf 1 / solidAngle()).
    Vec3 sample(double u1, double u2) const {
        return directionAround(axis, 1.0 - u1 * (1.0 - cosHalf), u2);
    }
};
/// A cone from `from` holding every direction towards the box: of the cones about three axes
/// (towards the centre, the mean direction to the corners, the sum of the normals of the faces
/// `from` lies outside) that hold the eight corners, the narrowest — a cone narrower than a
/// hemisphere is convex, so holding the corners it holds the box. Every direction when `from`
/// is inside the box, none of the three is narrower than a hemisphere, or the box is not
/// aimable(). About the centre, the cone is never wider than the one that holds the box's
/// bounding sphere (whose surface the corners lie on).
DirectionCone coneTowards(const Vec3 &from, const Box3 &box);
/// The angle between two unit vectors, accurate near 0 and π.
double angleBetween(const Vec3 &a, const Vec3 &b);

}  // namespace vdbp
