#include "integrators/path_integrator.h"

#include "media/free_flight.h"

namespace vdbp {

RadianceSample PathIntegrator::Li(const Ray &cameraRay, Rng &rng, ThreadState &ts) const {
    RadianceSample out;
    const Media &media = scene_.media;
    RGB bgL;
    const double tBackground = backgroundHit(cameraRay, bgL);

    Ray ray = cameraRay;
    RGB beta(1.0);
    for (int depth = 0; depth < scene_.settings.maxBounces; ++depth) {
        // Free flight to the next real collision, collecting emission on the way.
        const double tMax = depth == 0 ? tBackground : kInfinity;
        RGB emitted(0.0);
        const RealCollision rc = trackToCollision(
            media, ts.acc, ray, tMax, rng, media.hasEmission(), beta,
            [&](double t, const MediumPoint &mp, double maj) {
                if (depth == 0 && out.depth == kInfinity && significant(mp)) out.depth = t;
                if (!mp.emission.isBlack()) emitted += beta * mp.emission / maj;
            });
        const bool scattered = rc.scattered, escaped = rc.escaped;
        const Vec3 &pos = rc.position;
        const PhaseMix &phase = rc.phase;
        if (depth == 0) out.emission += emitted; else out.indirect += emitted;

        if (!scattered) {
            if (depth == 0) {
                if (escaped) {
                    out.background = beta * bgL;
                    out.transmittance = beta;
                    out.alpha = 1.0 - std::clamp(beta.average(), 0.0, 1.0);
                } else {
                    out.alpha = 1.0;
                }
            }
            break;
        }
        if (depth == 0) out.alpha = 1.0;

        // Next-event estimation towards every light.
        const Vec3 dOut = -ray.dir;
        const RGB direct = beta * directLight(pos, dOut, phase, rng, ts.acc);
        if (depth == 0) out.direct += direct; else out.indirect += direct;

        // Continue along a phase-sampled direction; Russian roulette on the throughput.
        const double u1 = rng.uniform(), u2 = rng.uniform();
        ray = {pos, phase.sample(ray.dir, u1, u2)};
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
