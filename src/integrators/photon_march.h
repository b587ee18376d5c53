// vdb_photon — the photon integrator's camera-ray march state, shared by its two source files:
// photon_integrator.cpp (the march, direct light, surfaces) and photon_gather.cpp (the photon
// gathers and the final gather). Private to src/integrators/.
#pragma once

#include "integrators/photon_integrator.h"

namespace vdbp {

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

}  // namespace vdbp
