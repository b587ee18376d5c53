// vdb_photon — the photon integrator's gathers (photon_integrator.h): the strata along a camera
// ray, the photon estimate at a gather point, and the final gather's phase-sampled paths back to
// where the light last scattered.
#include "integrators/photon_march.h"

#include "media/free_flight.h"

#include <algorithm>
#include <cmath>

namespace vdbp {

namespace {
/// A gather stratum spans at most this optical depth (at the step where it starts).
constexpr double kStratumTau = 0.1;
/// Final gather in strongly anisotropic media. The photon estimate weighs its k photons by
/// p(ω_i → d), and at |g| = 0.9 only ~2% of them count (effective sample size k·E[p]²/E[p²]):
/// neighbouring pixels then share the map's error, which falls only with the photon count
/// (not with k or spp). So, like Jensen's rule of tracing glossy surfaces on and reading the
/// map at diffuse ones, the gather path goes on from x' (direct light at each vertex) while its
/// directional memory Π|ḡ| (the mean cosines of its vertices, x included) exceeds this, at
/// most kMaxGlossyBounces vertices more. |g| = 0.9: 5 more vertices (0.9⁷ < 0.5); |g| ≤ 0.7:
/// none (the default g 0.3 media are unchanged). Albedo-1 cube at depth 4, g = 0.9, 1e6
/// photons, 64 spp: the map's share of the per-pixel error 2.6% → 0 (under 0.2%), the image
/// mean 1.006 → 1.002, 13× fewer photon queries and ~4× less time; the per-sample noise rises
/// (per-pixel 1.9% → 2.8%, path noise from the extra vertices).
constexpr double kGlossyMemory = 0.5;
constexpr int kMaxGlossyBounces = 8;
/// A final-gather path that is still inside after this many vertices (sky-only scenes, whose
/// "auto" traces 128 or more, integrators/gather_depth.cpp, or a final_gather_bounces set that
/// high) has diffused deep into the medium,
/// where the light is nearly isotropic with a small first-order (flux) term: there the map is
/// read with the phase function band-limited to kDiffusivePhaseOrder (exact for radiance of
/// that order) instead of the exact HG, whose weights leave few of the k photons counting when
/// |g| is large (unless gather_phase_order is set; the radiance cache, on for |g| ≤ 0.5, is
/// read as always). Isotropic media are unchanged. White furnace at τ 1000, g 0.9, 80k photons,
/// 256 spp, 16384 vertices (seed 0): pixels 0.990 … 1.029, rms of pixel − 1 0.66%
/// with the exact HG; order 1: 0.995 … 1.007, 0.23%; order 2: 0.996 … 1.012, 0.32%. Where
/// backscattering walks leave more paths inside (g −0.9: 0.987 … 1.011, 0.55% → 0.990 … 1.021,
/// 0.57%) or the phase is milder (g 0.7: 0.38% → 0.35%) it changes little: what is left there
/// is the map's own noise at those x', as at g 0.
constexpr int kDiffusiveVertices = 128;
constexpr int kDiffusivePhaseOrder = 1;
}  // namespace

double PhotonIntegrator::gatherSpacing(const March &m, const RGB &sigmaT) const {
    // About half a gather radius (the estimate is smooth at that scale), one step at first, and
    // short enough that the transmittance changes little inside the stratum.
    double h = m.lastRadius > 0 ? 0.5 * m.lastRadius : m.stepLen;
    const double st = sigmaT.maxComponent();
    if (st > 0) h = std::min(h, kStratumTau / st);
    return std::clamp(h, 0.25 * m.stepLen, 16.0 * m.stepLen);
}

RGB PhotonIntegrator::photonEstimate(const Vec3 &x, const Vec3 &dOut, const PhaseMix &phase,
                                     const RGB &sigmaS, ThreadState &ts, double &r, bool diffusive) const {
    r = 0;
    RGB E;
    if (cache_ && cache_->lookup(x, dOut, phase, sigmaS, ts.acc, ts.scratch, E, r)) return E;
    const RenderSettings &st = scene_.settings;
    ++ts.acc.counts.photonQueries;
    const int order = diffusive && st.gatherPhaseOrder < 0 ? kDiffusivePhaseOrder : st.gatherPhaseOrder;
    if (!st.densityNormalizedGather)
        return scene_.photons->estimate(x, dOut, phase, st.gatherK, st.maxGatherRadius, ts.scratch, &r, order);
    return scene_.photons->estimateNormalized(x, dOut, phase, st.gatherK, st.maxGatherRadius, ts.scratch,
                                              scene_.media, ts.acc, sigmaS, /*localLinear=*/true, &r, order);
}

RGB PhotonIntegrator::gatherAt(March &m, double a, double h, double weight, double sigma) const {
    const RenderSettings &st = scene_.settings;
    const double p = std::min(1.0, weight / kRouletteWeight);
    if (!(p > 0) || m.rng.uniform() >= p) return RGB(0.0);
    // The gather point. Per unit of extinction (the default) the stratum's weight is ∫T·σ_t, so
    // the point must be drawn with density ∝ σ_t over the stratum: two antithetic candidates
    // (a + u·h, a + (1 − u)·h), one of them chosen in proportion to its σ_t, which is exactly
    // ∝ σ_t wherever σ_t is linear across the stratum (a voxel's density ramp at a face). A
    // uniform point does not weigh the ramp's denser part more, where the light is brighter
    // (less of it escapes): the white furnace cube at optical depth 10 (σ_t·voxel 0.67), the
    // map's estimate at x' replaced by its exact value, read 0.991 with a uniform point, 1.0012
    // with the σ_t pair, 1.0005 with the pair also following T (below); at depth 30 the last
    // step took it from 1.0064 to 1.0045 (docs/accuracy.md). A pair with no medium
    // at all (in front of a dense cloud's edge, which may hold all the light the stratum sends)
    // is drawn again, up to 8 times, then the stratum contributes nothing. Per unit length
    // (density_normalized_gather false) the weight is ∫T: a uniform point, none drawn again.
    const bool byExtinction = st.densityNormalizedGather;
    Vec3 x;
    MediumPoint mp;
    // The candidates' u, 1 − u go through the inverse CDF of the transmittance over the stratum
    // at the σ_t of the step it began in (rate `sigma`), so that the pair also follows T.
    const double cdf = byExtinction && sigma > 0 ? -std::expm1(-sigma * h) : 0.0;
    const auto at = [&](double v) {
        if (!(cdf > 1e-9)) return a + v * h;
        return a + std::min(h, -std::log1p(-v * cdf) / sigma);
    };
    for (int tries = 0; tries < 8; ++tries) {
        const double u = m.rng.uniform();
        x = m.ray.at(at(u));
        mp = scene_.media.sample(x, m.ts.acc, false);
        if (!byExtinction) break;
        const Vec3 x2 = m.ray.at(at(1.0 - u));
        const MediumPoint mp2 = scene_.media.sample(x2, m.ts.acc, false);
        const double s1 = mp.sigmaT().average(), s2 = mp2.sigmaT().average();
        if (!(s1 + s2 > 0)) continue;
        if (m.rng.uniform() * (s1 + s2) >= s1) {
            x = x2;
            mp = mp2;
        }
        break;  // a point of a purely absorbing part is a sample too: it scatters nothing
    }
    if (mp.sigmaS.isBlack()) return RGB(0.0);
    const RGB sigmaT = mp.sigmaT();
    if (useFinalGather()) {
        // ω(x)·∫p·L_in by one phase-sampled ray (per unit length: σ_s(x)·∫p·L_in).
        const RGB F = finalGather(m, x, mp.phase);
        if (!st.densityNormalizedGather) return mp.sigmaS * F / p;
        RGB albedo;
        for (int c = 0; c < 3; ++c) albedo[c] = sigmaT[c] > 0 ? mp.sigmaS[c] / sigmaT[c] : 0.0;
        return albedo * F / p;
    }
    double r = 0;
    const RGB E = photonEstimate(x, -m.ray.dir, mp.phase, mp.sigmaS, m.ts, r);
    if (r > 0) m.lastRadius = r;
    if (!st.densityNormalizedGather) return E / p;  // per unit length, σ_s·L blurred over the ball
    // E estimates σ_s(x)·L_in; per unit of extinction that is ω(x)·L_in.
    RGB perExtinction;
    for (int c = 0; c < 3; ++c) perExtinction[c] = sigmaT[c] > 0 ? E[c] / sigmaT[c] : 0.0;
    return perExtinction / p;
}

RGB PhotonIntegrator::finalGather(March &m, const Vec3 &x, const PhaseMix &phase) const {
    const Media &media = scene_.media;
    // The light arriving at x along dIn and scattering into the camera ray's direction: dIn drawn
    // with density p(dIn → dOut), so the phase function needs no weight.
    const Vec3 dOut = -m.ray.dir;
    const double u1 = m.rng.uniform(), u2 = m.rng.uniform();
    const Vec3 dIn = phase.sample(dOut, u1, u2);
    // Spectral tracking back along the ray to where that light last scattered, x', collecting
    // the emission on the way (light emitted towards x). In strongly anisotropic media the path
    // goes on from x' (see kGlossyMemory): `d` is the direction the light travels into the
    // vertex the path has reached, `back` the ray to the next one.
    RGB beta(1.0), F(0.0);
    Vec3 d = dIn;
    Ray back{x, -dIn};
    double memory = std::abs(phase.meanCosine());  // Π |ḡ| over the path's vertices so far
    for (int bounce = 0;; ++bounce) {
        const RealCollision rc = trackToCollision(
            media, m.ts.acc, back, kInfinity, m.rng, media.hasEmission(), beta,
            [&](double, const MediumPoint &q, double maj) {
                if (!q.emission.isBlack()) F += beta * q.emission / maj;
            });
        if (rc.escaped) {
            // Light straight from the environment is direct light, which the shadow rays at the
            // vertex the ray left take, unless the environment is left to the photons or to the
            // gather's escaped rays (render.environment_direct): then it is taken here, and the
            // march's and the vertices' shadow rays leave it out. It is the radiance the light
            // sends, whatever its `visible` (which is for camera rays only).
            if (envByGather_)
                for (const auto &light : scene_.lights)
                    if (light->isEnvironment()) F += beta * light->phaseSampledRadiance(back.dir);
            return F;
        }
        if (!rc.scattered || beta.isBlack()) return F;
        memory *= std::abs(rc.phase.meanCosine());
        if ((memory > kGlossyMemory && bounce < kMaxGlossyBounces) || bounce < gatherBounces_) {
            // A vertex of a path that still remembers its direction, or in a medium too dense
            // for the map (integrators/gather_depth.h): its direct light (one shadow ray; none for the
            // sky when the escaped rays bring it), then one more phase-sampled flight instead of
            // the photon estimate.
            F += beta * directLightOne(rc.position, d, rc.phase, m.rng, m.ts.acc, envByGather_);
            const double v1 = m.rng.uniform(), v2 = m.rng.uniform();
            const Vec3 dNext = rc.phase.sample(d, v1, v2);
            back = {rc.position, -dNext};
            d = dNext;
            continue;
        }
        // At the last vertex x': the direct light (the sky's too, unless the map holds its
        // first scatterings: environment_direct "photons") and the photon estimate of the indirect
        // light, both as ∫p·L towards the previous vertex (the photon estimate is σ_s·∫p·L:
        // divided by σ_s(x')). With final_gather_direct "photons" the map holds the first
        // scatterings too and gives all of it. (One shadow ray: more did not lower the noise of
        // an albedo-1 cube at depth 4, g = 0.9. And to one light, picked by the light it brings
        // x' (directLightOne): sun + sky, 320×240, 4 spp, relMSE × CPU time 9.88e-3 → 9.04e-3 on
        // the Blender smoke at 1M photons, 4.91e-3 → 4.48e-3 on the cloud at 500k, against a
        // shadow ray to each; for sun and sky that pick is the same as by power.)
        RGB Ls(0.0);
        if (!scene_.settings.finalGatherDirectByPhotons)
            Ls = directLightOne(rc.position, d, rc.phase, m.rng, m.ts.acc, environmentByPhotons());
        double r = 0;
        const RGB E = photonEstimate(rc.position, d, rc.phase, rc.sigmaS, m.ts, r, bounce >= kDiffusiveVertices);
        if (r > 0) m.lastRadius = r;
        for (int c = 0; c < 3; ++c) Ls[c] += rc.sigmaS[c] > 0 ? E[c] / rc.sigmaS[c] : 0.0;
        return F + beta * Ls;
    }
}

void PhotonIntegrator::gatherInStep(March &m, double a, double len, const RGB &tStart,
                                    const RGB &sigmaT) const {
    const double b = a + len;
    double t = a;
    const bool perLength = !scene_.settings.densityNormalizedGather;
    // The weight of the stratum's ω·L_in over [t, t1) of this step: the exact ∫T·σ_t, the light
    // the step scatters there, consistent with what its transmittance takes away. (Without
    // density normalisation the estimate is per unit length: weight ∫T.)
    auto overlap = [&](double t1, RGB &w, double &share) {
        share = 0;
        for (int c = 0; c < 3; ++c) {
            const double e0 = std::exp(-sigmaT[c] * (t - a)), e1 = std::exp(-sigmaT[c] * (t1 - a));
            share = std::max(share, tStart[c] * (e0 - e1));
            w[c] = tStart[c] * (!perLength              ? e0 - e1
                                : sigmaT[c] > 1e-12 ? (e0 - e1) / sigmaT[c]
                                                    : (t1 - t) * e0);
        }
    };
    while (t < b) {
        RGB w;
        double share = 0;
        bool fresh = !m.indStarted || m.indA + m.indH <= t;
        if (!fresh) {
            overlap(std::min(b, m.indA + m.indH), w, share);
            // The stratum's length and roulette probability were planned from the σ_t of the
            // step it began in. Where the medium grows denser inside it (a thin step before a
            // density edge) its rest carries far more light than planned, and a rouletted
            // gather would come back weighted ≫ 1 (fireflies: the Blender smoke at its source,
            // a pixel at 13× the reference from one sample of 2). So a rouletted stratum ends
            // where it would take more than twice its planned share; one that was not
            // rouletted (p = 1) has no such weight and goes on. (The decision follows the
            // medium only, not the gather's outcome: no bias. The gather point was drawn over
            // the whole planned stratum, so it may lie past the end: the stratum's usual
            // smoothing, at the scale of half a gather radius.)
            if (m.indP < 1.0 && m.indTaken + share > 2.0 * m.indPlanned) fresh = true;
        }
        if (fresh) {
            // A new stratum from t: gather once at a uniform point of it. Strata restart where
            // an empty stretch (skipped cells) interrupted them.
            m.indStarted = true;
            m.indA = t;
            m.indH = gatherSpacing(m, sigmaT);
            double planned = 0;  // share of the ray's radiance the stratum can add (for the roulette)
            for (int c = 0; c < 3; ++c) planned = std::max(planned, tStart[c] * -std::expm1(-sigmaT[c] * m.indH));
            m.indPlanned = planned;
            m.indP = std::min(1.0, planned / kRouletteWeight);
            m.indTaken = 0;
            m.indE = gatherAt(m, m.indA, m.indH, planned, sigmaT.average());
            overlap(std::min(b, m.indA + m.indH), w, share);
        }
        m.indTaken += share;
        if (!m.indE.isBlack()) m.indirect += w * m.indE;
        const double next = std::min(b, m.indA + m.indH);
        if (!(next > t)) break;  // a stratum below the precision of t (a tiny step far out)
        t = next;
    }
}

}  // namespace vdbp
