#include "integrators/photon_integrator.h"

namespace vdbp {

/// State of one camera ray's march.
struct PhotonIntegrator::March {
    const Ray &ray;
    Rng &rng;
    ThreadState &ts;
    RGB T{1.0};                 ///< camera transmittance so far
    RGB direct{0.0}, indirect{0.0}, emission{0.0};
    double prevSigma = -1, prevE = 0; ///< previous step's σ_t (−1: none yet) and T·σ_a·Le
    double gatherT = -kInfinity, gatherReuse = 0;  ///< last gather position / re-use length
    RGB gathered{0.0};
    double depth = kInfinity;
    bool done = false;
};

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
    if (sigmaT.isBlack() && mp.emission.isBlack()) return;

    // The source term at x.
    const Vec3 dOut = -m.ray.dir;
    RGB direct(0.0), indirect(0.0);
    if (!mp.sigmaS.isBlack()) {
        direct = mp.sigmaS * directLight(x, dOut, mp.phase, m.rng, m.ts.acc);
        if (scene_.photons && scene_.photons->size()) {
            if (std::abs(t - m.gatherT) > m.gatherReuse) {
                double r = 0;
                m.gathered = scene_.photons->estimate(x, dOut, mp.phase, st.gatherK,
                                                      st.maxGatherRadius, m.ts.scratch, &r);
                m.gatherT = t;
                m.gatherReuse = 0.25 * r;
            }
            indirect = m.gathered;
        }
    }

    // Exact integral of a constant source over the step, then attenuate.
    RGB w;
    for (int c = 0; c < 3; ++c) w[c] = m.T[c] * len * oneMinusExpOverX(sigmaT[c] * len);
    m.direct += w * direct;
    m.indirect += w * indirect;
    m.emission += w * mp.emission;
    if (m.depth == kInfinity && sigma * len > 1e-3) m.depth = t;
    m.T *= exp(sigmaT * -len);
    if (m.T.maxComponent() < st.minTransmittance) m.done = true;
}

RadianceSample PhotonIntegrator::Li(const Ray &ray, Rng &rng, ThreadState &ts) const {
    RadianceSample out;
    RGB bgL;
    const double tBackground = backgroundHit(ray, bgL);
    March m{ray, rng, ts};
    const double stepLen = std::max(scene_.settings.step * scene_.media.finestVoxel(), 1e-12);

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
    if (!m.done) out.background = m.T * bgL;
    out.alpha = 1.0 - std::clamp(m.done ? 0.0 : m.T.average(), 0.0, 1.0);
    out.depth = m.depth;
    out.L = out.direct + out.indirect + out.emission + out.background;
    return out;
}

}  // namespace vdbp
