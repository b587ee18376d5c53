#include "integrators/photon_integrator.h"

namespace vdbp {

namespace {
/// Shadow rays and gathers are taken with probability min(1, w / kRouletteWeight), w the share
/// of the camera ray's remaining radiance the step can add, T·(1 − e^{−σ_t Δ}), and weighted
/// by 1/p (Russian roulette: unbiased). Σ w ≤ 1 along a ray, so a ray makes at most about
/// 1/kRouletteWeight such evaluations beyond the steps that each carry more than that share.
constexpr double kRouletteWeight = 0.01;
/// A gather stratum spans at most this optical depth (at the step where it starts).
constexpr double kStratumTau = 0.1;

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
    double prevSigma = -1, prevE = 0; ///< previous step's σ_t (−1: none yet) and T·σ_a·Le
    // The current stratum of the photon-gather sampling, [indA, indA + indH), and the estimate
    // gathered at a uniformly chosen point of it.
    bool indStarted = false;
    double indA = 0, indH = 0;
    RGB indE{0.0};
    double lastRadius = 0;      ///< gather radius of the last estimate
    double depth = kInfinity;
    bool done = false;
};

bool PhotonIntegrator::environmentByPhotons() const {
    return scene_.settings.environmentByPhotons && scene_.photons && scene_.photons->size();
}

double PhotonIntegrator::gatherSpacing(const March &m, const RGB &sigmaT) const {
    // About half a gather radius (the estimate is smooth at that scale), one step at first, and
    // short enough that the transmittance changes little inside the stratum.
    double h = m.lastRadius > 0 ? 0.5 * m.lastRadius : m.stepLen;
    const double st = sigmaT.maxComponent();
    if (st > 0) h = std::min(h, kStratumTau / st);
    return std::clamp(h, 0.25 * m.stepLen, 16.0 * m.stepLen);
}

double PhotonIntegrator::densityRatio(const Vec3 &x, double r, const RGB &sigmaS,
                                      Media::Accessor &acc) const {
    // σ_s averaged over the gather ball at 8 fixed points (±r/2 on each axis) and the centre.
    double sum = sigmaS.average();
    const double h = 0.5 * r;
    for (int i = 0; i < 8; ++i) {
        const Vec3 q = x + Vec3(i & 1 ? h : -h, i & 2 ? h : -h, i & 4 ? h : -h);
        sum += scene_.media.sample(q, acc, false).sigmaS.average();
    }
    const double mean = sum / 9.0;
    if (!(mean > 0)) return 1.0;
    return std::min(sigmaS.average() / mean, 8.0);
}

RGB PhotonIntegrator::gatherAt(March &m, double t, double weight) const {
    const RenderSettings &st = scene_.settings;
    const double p = std::min(1.0, weight / kRouletteWeight);
    if (!(p > 0) || m.rng.uniform() >= p) return RGB(0.0);
    const Vec3 x = m.ray.at(t);
    const MediumPoint mp = scene_.media.sample(x, m.ts.acc, false);
    if (mp.sigmaS.isBlack()) return RGB(0.0);
    double r = 0;
    RGB E = scene_.photons->estimate(x, -m.ray.dir, mp.phase, st.gatherK, st.maxGatherRadius,
                                     m.ts.scratch, &r, st.gatherPhaseOrder);
    if (r > 0) {
        m.lastRadius = r;
        if (st.densityNormalizedGather) E *= densityRatio(x, r, mp.sigmaS, m.ts.acc);
    }
    return E / p;
}

void PhotonIntegrator::gatherInStep(March &m, double a, double len, const RGB &tStart,
                                    const RGB &sigmaT) const {
    const double b = a + len;
    double t = a;
    while (t < b) {
        if (!m.indStarted || m.indA + m.indH <= t) {
            // A new stratum from t: gather once at a uniform point of it. Strata restart where
            // an empty stretch (skipped cells) interrupted them.
            m.indStarted = true;
            m.indA = t;
            m.indH = gatherSpacing(m, sigmaT);
            double w = 0;  // share of the ray's radiance the stratum can add (for the roulette)
            for (int c = 0; c < 3; ++c) w = std::max(w, tStart[c] * -std::expm1(-sigmaT[c] * m.indH));
            m.indE = gatherAt(m, m.indA + m.rng.uniform() * m.indH, w);
        }
        // Weight the stratum's estimate by the exact ∫T over its overlap with this step.
        const double t1 = std::min(b, m.indA + m.indH);
        if (!m.indE.isBlack()) {
            RGB w;
            for (int c = 0; c < 3; ++c) {
                const double e0 = std::exp(-sigmaT[c] * (t - a)), e1 = std::exp(-sigmaT[c] * (t1 - a));
                w[c] = tStart[c] * (sigmaT[c] > 1e-12 ? (e0 - e1) / sigmaT[c] : (t1 - t) * e0);
            }
            m.indirect += w * m.indE;
        }
        t = t1;
    }
}

void PhotonIntegrator::marchStep(March &m, double a, double len, int depth) const {
    const RenderSettings &st = scene_.settings;
    const double t = a + m.rng.uniform() * len;
    const Vec3 x = m.ray.at(t);
    const MediumPoint mp = scene_.media.sample(x, m.ts.acc, scene_.media.hasEmission());
    const RGB sigmaT = mp.sigmaT();

    // Halve the step where the medium changes too fast: by optical depth over the step, or by
    // the emitted radiance this step would add relative to the previous one. (The lighting
    // estimates are noisy, so they do not drive the subdivision; the medium does.)
    const double sigma = sigmaT.average();
    const double e = (m.T * mp.emission).average();  // emitted radiance per unit length here
    if (depth < st.maxSubdivisions && m.prevSigma >= 0) {
        const bool opticalJump = std::abs(sigma - m.prevSigma) * len > st.adaptiveThreshold;
        const bool emissionJump = std::abs(e - m.prevE) > st.adaptiveThreshold * std::max(e, m.prevE) &&
                                  std::max(e, m.prevE) * len > 1e-4 * (m.emission.average() + 1e-3);
        if (opticalJump || emissionJump) {
            marchStep(m, a, 0.5 * len, depth + 1);
            if (!m.done) marchStep(m, a + 0.5 * len, 0.5 * len, depth + 1);
            return;
        }
    }
    m.prevSigma = sigma;
    m.prevE = e;

    // Photon gathers sample the ray on their own, coarser strata (the estimate is smooth at the
    // scale of its radius).
    if (scene_.photons && scene_.photons->size()) gatherInStep(m, a, len, m.T, sigmaT);
    if (sigmaT.isBlack() && mp.emission.isBlack()) return;

    // Direct light: one shadow ray per light, Russian-rouletted where little can be seen.
    RGB direct(0.0);
    if (!mp.sigmaS.isBlack()) {
        const double p = roulette(m.T, sigmaT, len);
        if (p > 0 && m.rng.uniform() < p)
            direct = mp.sigmaS * directLight(x, -m.ray.dir, mp.phase, m.rng, m.ts.acc,
                                             environmentByPhotons()) / p;
    }

    // Exact integral of a constant source over the step, then attenuate.
    RGB w;
    for (int c = 0; c < 3; ++c) w[c] = m.T[c] * len * oneMinusExpOverX(sigmaT[c] * len);
    m.direct += w * direct;
    m.emission += w * mp.emission;
    if (m.depth == kInfinity && significant(mp)) m.depth = t;
    m.T *= exp(sigmaT * -len);
    if (m.T.maxComponent() < st.minTransmittance) m.done = true;
}

RadianceSample PhotonIntegrator::Li(const Ray &ray, Rng &rng, ThreadState &ts) const {
    RadianceSample out;
    RGB bgL;
    const double tBackground = backgroundHit(ray, bgL);
    const double stepLen = std::max(scene_.settings.step * scene_.media.finestVoxel(), 1e-12);
    March m{ray, rng, ts, stepLen};

    // Walk the majorant cells; march the non-empty ones in steps of about stepLen.
    MajorantGrid::Iterator it(scene_.media.majorants(), ray, 0.0, tBackground);
    double t0, t1, maj;
    while (!m.done && it.next(t0, t1, maj)) {
        if (!(maj > 0) || !(t1 > t0)) continue;
        const int n = std::max(1, int(std::ceil((t1 - t0) / stepLen)));
        const double len = (t1 - t0) / n;
        for (int i = 0; i < n && !m.done; ++i) marchStep(m, t0 + i * len, len, 0);
    }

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

}  // namespace vdbp
