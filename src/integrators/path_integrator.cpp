#include "integrators/path_integrator.h"

#include "media/free_flight.h"

namespace vdbp {

RadianceSample PathIntegrator::Li(const Ray &cameraRay, Rng &rng, ThreadState &ts) const {
    RadianceSample out;
    const Media &media = scene_.media;
    const SurfaceScene *surfaces = scene_.surfaces;

    Ray ray = cameraRay;
    RGB beta(1.0);
    bool camera = true;     // the camera ray's own segment
    bool primary = true;    // camera ray and its mirror/glass continuations (the AOVs' "direct")
    bool specular = false;  // left a specular surface since the last next-event estimation
    // The ray left a medium vertex whose next-event estimation gave the phase-sampled lights
    // (the environment) half their weight: if it escapes, it adds the other half (MIS).
    bool misEscape = false;
    bool misPrimary = false;  // ... and that vertex was the camera path's first (AOV "direct")
    for (int depth = 0; depth < scene_.settings.maxBounces; ++depth) {
        // Where the segment ends: the nearest surface, or — for rays that next-event estimation
        // did not cover (the camera's, and those after a mirror or glass) — a light.
        SurfaceHit hit;
        const bool toSurface = surfaces && surfaces->intersect(ray, kInfinity, hit);
        RGB bgL(0.0);
        const bool seesLights = camera || specular;
        const double tLight = seesLights ? backgroundHit(ray, bgL, specular) : kInfinity;
        const bool surfaceFirst = toSurface && hit.t < tLight;
        const double tMax = surfaceFirst ? hit.t : tLight;

        // Free flight to the next real collision, collecting emission on the way.
        RGB emitted(0.0);
        const RealCollision rc = trackToCollision(
            media, ts.acc, ray, tMax, rng, media.hasEmission(), beta,
            [&](double t, const MediumPoint &mp, double maj) {
                if (camera && out.depth == kInfinity && significant(mp)) out.depth = t;
                if (!mp.emission.isBlack()) emitted += beta * mp.emission / maj;
            });
        if (primary) out.emission += emitted; else out.indirect += emitted;

        if (rc.scattered) {
            if (camera) out.alpha = 1.0;
            // Next-event estimation towards every light. The environment is sampled through the
            // phase function, which is also how the path continues: the two estimators share
            // the environment half and half (the power heuristic for two equal pdfs), unless
            // the path cannot continue (max_bounces).
            misEscape = depth + 1 < scene_.settings.maxBounces;
            misPrimary = primary;
            const RGB direct = beta * directLight(rc.position, -ray.dir, rc.phase, rng, ts.acc, false,
                                                  misEscape ? 0.5 : 1.0);
            if (primary) out.direct += direct; else out.indirect += direct;
            // Continue along a phase-sampled direction.
            const double u1 = rng.uniform(), u2 = rng.uniform();
            ray = {rc.position, rc.phase.sample(ray.dir, u1, u2)};
            camera = primary = specular = false;
        } else if (!rc.escaped) {  // absorbed
            if (camera) out.alpha = 1.0;
            break;
        } else if (!surfaceFirst) {  // reached a light, or left the scene
            if (seesLights) {
                if (primary) {
                    out.background = beta * bgL;
                    out.transmittance = beta;
                    out.alpha = 1.0 - std::clamp(beta.average(), 0.0, 1.0);
                } else {
                    out.indirect += beta * bgL;
                }
            } else if (misEscape) {
                RGB Le(0.0);
                for (const auto &light : scene_.lights) Le += light->phaseSampledRadiance(ray.dir);
                if (misPrimary) out.direct += 0.5 * beta * Le; else out.indirect += 0.5 * beta * Le;
            }
            break;
        } else {
            // A surface: occluders stop the path, diffuse surfaces take next-event estimation
            // and a cosine-sampled bounce, mirrors and glass turn it.
            if (camera) out.alpha = 1.0;
            const Material &mat = *hit.material;
            if (mat.kind() == Material::Kind::Occluder) break;
            if (mat.kind() == Material::Kind::Diffuse) {
                const RGB direct = beta * surfaceDirect(hit, ray.dir, rng, ts.acc);
                if (primary) out.direct += direct; else out.indirect += direct;
            }
            SurfaceSample s;
            const double u1 = rng.uniform(), u2 = rng.uniform();
            if (!mat.sample(ray.dir, hit.n, u1, u2, s)) break;
            const bool isSpecular = mat.kind() == Material::Kind::Specular;
            beta *= s.weight * s.radianceScale;
            ray = spawnRay(hit, s.dir);
            camera = misEscape = false;
            primary = primary && isSpecular;
            specular = isSpecular;
        }

        // Russian roulette on the throughput.
        if (depth >= 3) {
            const double q = std::min(1.0, beta.maxComponent());
            if (rng.uniform() >= q) break;
            beta /= q;
        }
    }
    out.L = out.direct + out.indirect + out.emission + out.background;
    return out;
}

}  // namespace vdbp
