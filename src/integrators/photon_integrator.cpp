// vdb_photon — the photon integrator (photon_integrator.h): its rules resolved for the scene,
// the camera-ray march with its direct light and emission, and surfaces; the gathers are in
// photon_gather.cpp.
#include "integrators/photon_march.h"

#include "integrators/gather_depth.h"

#include "core/memory.h"
#include "media/free_flight.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

namespace vdbp {

namespace {
/// The probability a step's shadow rays are taken with (kRouletteWeight, photon_march.h).
double roulette(const RGB &T, const RGB &sigmaT, double len) {
    double w = 0;
    for (int c = 0; c < 3; ++c) w = std::max(w, T[c] * -std::expm1(-sigmaT[c] * len));
    return std::min(1.0, w / kRouletteWeight);
}
}  // namespace

PhotonIntegrator::PhotonIntegrator(const SceneView &scene) : Integrator(scene) {
    const RenderSettings &st = scene_.settings;
    // Resolved once: it is asked at every march step and final gather.
    const bool otherLight = hasNonEnvironmentLight(scene_.lights);
    const bool haveMap = scene_.photons && scene_.photons->size();
    hasSky_ = std::any_of(scene_.lights.begin(), scene_.lights.end(),
                          [](const auto &l) { return l->isEnvironment(); });
    multipleShare_ = scene_.photons ? scene_.photons->multipleScatteringShare() : -1;
    finalGather_ = st.finalGatherOn(multipleShare_, scene_.media.hasEmission(), hasSky_ && !otherLight,
                                    scene_.surfaces != nullptr);
    envByPhotons_ = st.environmentByPhotonsOn(otherLight) && haveMap;
    envByGather_ = envByPhotons_ || (haveMap && st.environmentByFinalGatherOn(otherLight, useFinalGather()));
    if (scene_.photons && useFinalGather()) {
        medianBallScatterings_ = probeBallScatterings(*scene_.photons, scene_.media, st.gatherK,
                                                      st.maxGatherRadius);
        gatherBounces_ = st.finalGatherBounces.value_or(autoGatherBounces());
    }
    const int order = radianceCacheOrder(st, scene_.media);
    if (!scene_.photons || scene_.photons->size() == 0 || order < 0) return;
    RadianceCache::Params p;
    p.k = st.gatherK;
    p.maxRadius = st.maxGatherRadius;
    p.order = order;
    // Measured on the cloud sample (320×240, 500k photons, 4 spp; relMSE × CPU time against the
    // path reference): final gather 4.7e-3 at 1 radius, 3.8e-3 at 2, 3.7e-3 at 3 (its mean 0.7%
    // low); plain gather (96×72, 200k photons, 2 spp: relMSE) 1.72e-3 at 1 radius, 1.85e-3 at 2
    // (its mean 2% high), 2.04e-3 without the cache.
    p.spacingRadii = st.radianceCacheSpacing > 0 ? st.radianceCacheSpacing : useFinalGather() ? 2.0 : 1.0;
    p.densityNormalized = st.densityNormalizedGather;
    // A quarter of the run's limit (not of what is free now, which varies from run to run: the
    // lattice, and so the image, must not).
    const uint64_t limit = memoryLimitBytes();
    p.memoryBudget = limit == UINT64_MAX ? 0 : limit / 4;
    auto cache = std::make_unique<RadianceCache>(*scene_.photons, scene_.media, p);
    if (cache->usable()) cache_ = std::move(cache);
}

std::string PhotonIntegrator::statsLine() const {
    std::string head = shadowCacheLine();
    if (hasSky_ && scene_.photons)
        head += std::string(head.empty() ? "" : "\n") + "environment_direct: " + environmentDirectName() +
                (scene_.settings.environmentDirect == RenderSettings::EnvironmentDirect::Auto ? " (\"auto\")" : "");
    if (scene_.photons && scene_.photons->size()) {
        // How "auto" decided (RenderSettings::finalGatherOn), for a render that is slower or
        // noisier than expected.
        std::ostringstream os;
        if (!head.empty()) os << head << "\n";
        os << "final gather: " << (finalGather_ ? "on" : "off");
        if (!scene_.settings.finalGather && scene_.surfaces == nullptr && multipleShare_ >= 0)
            os << " (\"auto\": " << std::lround(100 * multipleShare_) << "% of the photon pass's scatterings came "
               << "after a photon's first; in emitting media on from "
               << std::lround(100 * RenderSettings::kFinalGatherMinMultipleShare) << "% or with the sky the only light, "
               << "else always)";
        head = os.str();
    }
    if (medianBallScatterings_ > 0) {
        std::ostringstream os;
        if (!head.empty()) os << head << "\n";
        os << "final gather: the map's gather balls span a median " << medianBallScatterings_
           << " scattering lengths; ";
        if (gatherBounces_ > 0) os << gatherBounces_ << " more vertices before the map is read";
        else os << "the map is read at the first vertex";
        if (!scene_.settings.finalGatherBounces)
            os << " (final_gather_bounces \"auto\": " << autoGatherBouncesRule(skyOnlyByGather(), emissionOnly()) << ")";
        head = os.str();
    }
    if (!cache_) return head;
    std::ostringstream os;
    if (!head.empty()) os << head << "\n";
    os << "radiance cache: spacing " << cache_->spacing() << " (order " << cache_->order() << "), "
       << cache_->filledPoints() << " of " << cache_->capacityPoints() << " points filled, "
       << formatBytes(cache_->filledPoints() * cache_->capacityBytes() / std::max<size_t>(1, cache_->capacityPoints()))
       << " of at most " << formatBytes(cache_->capacityBytes());
    return os.str();
}

int PhotonIntegrator::radianceCacheOrder(const RenderSettings &st, const Media &media) {
    const int autoOrder = RadianceCache::autoOrder(media.maxAbsPhaseG());
    if (st.radianceCache && !*st.radianceCache) return -1;
    if (!st.radianceCache && autoOrder < 0) return -1;
    if (st.gatherPhaseOrder >= 0) return std::min(st.gatherPhaseOrder, RadianceCache::kMaxOrder);
    return autoOrder >= 0 ? autoOrder : RadianceCache::kMaxOrder;
}

bool PhotonIntegrator::skyOnlyByGather() const {
    return hasSky_ && envByGather_ && !hasNonEnvironmentLight(scene_.lights);
}

bool PhotonIntegrator::emissionOnly() const {
    return scene_.lights.empty() && scene_.media.hasEmission();
}

int PhotonIntegrator::autoGatherBounces() const {
    return vdbp::autoGatherBounces(medianBallScatterings_, skyOnlyByGather(), emissionOnly(),
                                   scene_.media.maxAbsPhaseG());
}

const char *PhotonIntegrator::environmentDirectName() const {
    return envByPhotons_ ? "photons" : envByGather_ ? "final_gather" : "shadow_rays";
}

void PhotonIntegrator::marchStep(March &m, double a, double len, int depth) const {
    const RenderSettings &st = scene_.settings;
    ++m.ts.acc.counts.marchSteps;
    // Two antithetic samples, at a + u·Δ and a + (1 − u)·Δ: their mean σ_t is an unbiased
    // estimate of the step's optical depth that is exact wherever σ_t is linear across the step
    // (a single jittered sample would make the camera transmittance behind a density edge
    // noisy). The first is also the step's sample of the source term.
    const double u = m.rng.uniform();
    const double t = a + u * len;
    const Vec3 x = m.ray.at(t);
    const MediumPoint mp = scene_.media.sample(x, m.ts.acc, scene_.media.hasEmission());
    const MediumPoint mq = scene_.media.sample(m.ray.at(a + (1.0 - u) * len), m.ts.acc,
                                               scene_.media.hasEmission());
    const RGB sigmaT = (mp.sigmaT() + mq.sigmaT()) * 0.5;  // the step's mean σ_t
    // The emission source σ_a·Le, like σ_t, as the mean of both samples (exact for a linear
    // ramp, and for a pure absorber of uniform Le it gives exactly Le·(1 − e^{−τ}) per step).
    const RGB emission = (mp.emission + mq.emission) * 0.5;

    // Halve the step where the medium changes too fast: by optical depth across the step or
    // from the previous step, or by the emitted radiance this step would add relative to the
    // previous one. (The lighting estimates are noisy, so they do not drive the subdivision;
    // the medium does.)
    const double e = (m.T * emission).average();  // emitted radiance per unit length here
    if (depth < st.maxSubdivisions) {
        const double across = (mp.sigmaT() - mq.sigmaT()).maxAbs();
        const double fromPrev = m.prevSigma >= 0 ? std::abs(sigmaT.maxComponent() - m.prevSigma) : 0.0;
        const bool opticalJump = std::max(across, fromPrev) * len > st.adaptiveThreshold;
        const bool emissionJump = m.prevE >= 0 &&
                                  std::abs(e - m.prevE) > st.adaptiveThreshold * std::max(e, m.prevE) &&
                                  std::max(e, m.prevE) * len > 1e-4 * (m.emission.average() + 1e-3);
        if (opticalJump || emissionJump) {
            marchStep(m, a, 0.5 * len, depth + 1);
            if (!m.done) marchStep(m, a + 0.5 * len, 0.5 * len, depth + 1);
            return;
        }
    }
    m.prevSigma = sigmaT.maxComponent();
    m.prevE = e;
    // Photon gathers sample the ray on their own, coarser strata (the estimate is smooth at the
    // scale of its radius).
    if (scene_.photons && scene_.photons->size()) gatherInStep(m, a, len, m.T, sigmaT);
    if (sigmaT.isBlack() && emission.isBlack()) return;

    // The sources (direct light, emission) integrate over the step as two halves, the earlier
    // sample's coefficients on the first and the later's on the second, each attenuated by what
    // lies before it: exact for a constant source in each half. (One constant over the whole
    // step, with the pair's mean σ_t, weighed the far half as much as the near one; where the
    // density rises or falls across a thick step that read the sun-lit Blender smoke dark:
    // 0.9915 of the path tracer's at the default step, 0.943 at 2 voxels and 0.876 at 4 without
    // halving.) The transmittance below still takes the pair's mean.
    const bool pFirst = u <= 0.5;
    const MediumPoint &m1 = pFirst ? mp : mq, &m2 = pFirst ? mq : mp;
    const double t1 = pFirst ? t : a + (1.0 - u) * len, t2 = pFirst ? a + (1.0 - u) * len : t;
    const double half = 0.5 * len;
    const RGB st1 = m1.sigmaT(), st2 = m2.sigmaT();
    RGB w1, w2;
    for (int c = 0; c < 3; ++c) {
        w1[c] = m.T[c] * half * oneMinusExpOverX(st1[c] * half);
        w2[c] = m.T[c] * std::exp(-st1[c] * half) * half * oneMinusExpOverX(st2[c] * half);
    }

    // Direct light: shadow_rays shadow rays per light, Russian-rouletted where little can be seen,
    // at one of the two samples, chosen in proportion to what its half scatters (a sample in a
    // part of the step with no scattering medium, past a density edge, is never chosen).
    const RGB a1 = w1 * m1.sigmaS, a2 = w2 * m2.sigmaS;
    const double q1 = a1.average(), q2 = a2.average();
    if (q1 + q2 > 0) {
        const double p = roulette(m.T, sigmaT, len);
        if (p > 0 && m.rng.uniform() < p) {
            const bool first = m.rng.uniform() * (q1 + q2) < q1;
            const Vec3 xs = m.ray.at(first ? t1 : t2);
            const PhaseMix &phase = first ? m1.phase : m2.phase;
            RGB direct(0.0);
            const int n = std::max(1, st.shadowRays);
            for (int i = 0; i < n; ++i)
                direct += directLight(xs, -m.ray.dir, phase, m.rng, m.ts.acc, envByGather_);
            m.direct += (first ? a1 : a2) * direct * ((q1 + q2) / ((first ? q1 : q2) * p * n));
        }
    }
    m.emission += w1 * m1.emission + w2 * m2.emission;
    if (m.depth == kInfinity && significant(mp)) m.depth = t;
    m.T *= exp(sigmaT * -len);
    if (m.T.maxComponent() < st.minTransmittance) m.done = true;
}

void PhotonIntegrator::march(March &m, double tEnd) const {
    // Walk the majorant cells; march the non-empty ones in steps of about stepLen.
    MajorantGrid::Iterator it(scene_.media.majorants(), m.ray, 0.0, tEnd);
    double t0, t1, maj;
    while (!m.done && it.next(t0, t1, maj)) {
        if (!(maj > 0) || !(t1 > t0)) continue;
        const int n = std::max(1, int(std::ceil((t1 - t0) / m.stepLen)));
        const double len = (t1 - t0) / n;
        for (int i = 0; i < n && !m.done; ++i) marchStep(m, t0 + i * len, len, 0);
    }
}

RadianceSample PhotonIntegrator::Li(const Ray &ray, Rng &rng, ThreadState &ts) const {
    if (scene_.surfaces) return liWithSurfaces(ray, rng, ts);
    RadianceSample out;
    RGB bgL;
    const double tBackground = backgroundHit(ray, bgL);
    const double stepLen = std::max(scene_.settings.step * scene_.media.finestVoxel(), 1e-12);
    March m{ray, rng, ts, stepLen};
    march(m, tBackground);

    out.direct = m.direct;
    out.indirect = m.indirect;
    out.emission = m.emission;
    if (!m.done) {
        out.background = m.T * bgL;
        out.transmittance = m.T;
    }
    out.alpha = 1.0 - std::clamp(m.done ? 0.0 : m.T.average(), 0.0, 1.0);
    out.depth = m.depth;
    out.L = out.direct + out.indirect + out.emission + out.background;
    return out;
}

// ---------------------------------------------------------------------------------------------
// Surfaces: the march ends at the nearest surface; diffuse surfaces are shaded, specular ones
// continue the camera ray.
// ---------------------------------------------------------------------------------------------

RGB PhotonIntegrator::surfacePhotons(const SurfaceHit &hit, const Vec3 &dIn, ThreadState &ts) const {
    // ρ/π · (caustic + global flux density), each map with its own k, on the face the ray saw.
    const RenderSettings &st = scene_.settings;
    const Vec3 side = dIn.dot(hit.n) < 0 ? hit.n : -hit.n;
    RGB E(0.0);
    if (scene_.causticPhotons && scene_.causticPhotons->size())
        E += scene_.causticPhotons->flux(hit.p, side, st.causticGatherK, st.maxGatherRadius,
                                         ts.causticScratch);
    if (scene_.globalPhotons && scene_.globalPhotons->size())
        E += scene_.globalPhotons->flux(hit.p, side, st.surfaceGatherK, st.maxGatherRadius,
                                        ts.globalScratch);
    return E * hit.material->albedo() * kInvPi;
}

RadianceSample PhotonIntegrator::liWithSurfaces(const Ray &cameraRay, Rng &rng, ThreadState &ts) const {
    RadianceSample out;
    const double stepLen = std::max(scene_.settings.step * scene_.media.finestVoxel(), 1e-12);
    Ray ray = cameraRay;
    RGB beta(1.0);  // throughput of the mirror/glass bounces so far
    bool ended = false;
    for (int bounce = 0; bounce <= kMaxSpecularBounces; ++bounce) {
        // This segment ends at the nearest surface or light (every light after a mirror or glass).
        SurfaceHit hit;
        const bool toSurface = scene_.surfaces->intersect(ray, kInfinity, hit);
        RGB bgL;
        const double tLight = backgroundHit(ray, bgL, bounce > 0);
        const bool surfaceFirst = toSurface && hit.t < tLight;
        March m{ray, rng, ts, stepLen};
        march(m, surfaceFirst ? hit.t : tLight);
        out.direct += beta * m.direct;
        out.indirect += beta * m.indirect;
        out.emission += beta * m.emission;
        if (bounce == 0) out.depth = m.depth;
        if (m.done) { ended = true; break; }
        beta *= m.T;
        if (!surfaceFirst) {
            out.background = beta * bgL;
            out.transmittance = beta;
            break;
        }
        ended = true;
        const Material &mat = *hit.material;
        if (mat.kind() == Material::Kind::Occluder) break;
        if (mat.kind() == Material::Kind::Diffuse) {
            out.direct += beta * surfaceDirect(hit, ray.dir, rng, ts.acc);
            out.indirect += beta * surfacePhotons(hit, ray.dir, ts);
            break;
        }
        SurfaceSample s;
        const double u1 = rng.uniform(), u2 = rng.uniform();
        if (!mat.sample(ray.dir, hit.n, u1, u2, s)) break;
        beta *= s.weight * s.radianceScale;
        ray = spawnRay(hit, s.dir);
        ended = false;
    }
    out.alpha = ended ? 1.0 : 1.0 - std::clamp(out.transmittance.average(), 0.0, 1.0);
    out.L = out.direct + out.indirect + out.emission + out.background;
    return out;
}

}  // namespace vdbp
