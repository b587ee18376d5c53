#include "integrators/photon_integrator.h"

#include "integrators/gather_depth.h"

#include "core/memory.h"
#include "media/free_flight.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

namespace vdbp {

namespace {
/// Shadow rays and gathers are taken with probability min(1, w / kRouletteWeight), w the share
/// of the camera ray's remaining radiance the step can add, T·(1 − e^{−σ_t Δ}), and weighted
/// by 1/p (Russian roulette: unbiased). Σ w ≤ 1 along a ray, so a ray makes at most about
/// 1/kRouletteWeight such evaluations beyond the steps that each carry more than that share.
/// Measured (320×240, 4 spp, 3 interleaved runs at load 3, relMSE × CPU time against the path
/// reference): Blender smoke (200k photons) 0.01: 1.31e-2, 0.02: 1.18e-2, 0.03: 1.16e-2, 0.05:
/// 1.34e-2, 0.1: 1.48e-2; cloud (500k) 0.01: 4.76e-3, 0.02: 4.53e-3, 0.03: 4.92e-3. Kept at 0.01:
/// the 5–10% gain is near the timing noise, and 0.02 adds per-pixel noise that takes the white
/// furnace (g 0, τ 4, plain gather, 128 spp) to 1.025, past its 2% per pixel bound.
constexpr double kRouletteWeight = 0.01;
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

double roulette(const RGB &T, const RGB &sigmaT, double len) {
    double w = 0;
    for (int c = 0; c < 3; ++c) w = std::max(w, T[c] * -std::expm1(-sigmaT[c] * len));
    return std::min(1.0, w / kRouletteWeight);
}
}  // namespace

/// State of one camera ray's march.
struct PhotonIntegrator::March {
    const Ray &ray;
    Rng &rng;
    ThreadState &ts;
    double stepLen;
    RGB T{1.0};                 ///< camera transmittance so far
    RGB direct{0.0}, indirect{0.0}, emission{0.0};
    double prevSigma = -1, prevE = -1; ///< previous step's max-channel σ_t, T·σ_a·Le (−1: none yet)
    // The current stratum of the photon-gather sampling, [indA, indA + indH), and the estimate
    // gathered at a uniformly chosen point of it (where the medium scatters).
    bool indStarted = false;
    double indA = 0, indH = 0;
    double indPlanned = 0, indP = 1;  ///< the stratum's share w as planned, its roulette probability
    double indTaken = 0;        ///< its share ∫T·σ_t (max channel) over the steps it has covered
    RGB indE{0.0};              ///< ω·L_in; σ_s·L_in without density normalisation
    double lastRadius = 0;      ///< gather radius of the last estimate
    double depth = kInfinity;
    bool done = false;
};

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
