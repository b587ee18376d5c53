// vdb_photon — the one free-flight routine every integrator shares.
//
// sampleFreeFlight() walks the majorant grid along a ray and proposes tentative collisions with
// density σ̄ (the cell's majorant), exactly as pbrt-v4's SampleT_maj: the caller's callback sees
// each one with the medium there and decides what happens (null collision, scattering,
// absorption) by returning whether to keep walking. Delta tracking, spectral tracking, residual
// ratio tracking and the photon tracer are all written as callbacks on top of the same walk.
//
// Bounded work. The number of tentative collisions along a flight is the majorant's optical
// depth, which a single absurd voxel (1e32 from one flipped exponent bit) makes astronomical in
// its majorant cell. A flight therefore gives up (FlightEnd::GaveUp) after
// kMaxTentativePerCell tentative collisions in one majorant cell or kMaxTentativeCollisions in
// all; the callers count that as absorption (zero transmittance, an absorbed photon or path).
// Real media stay far below both: a cell spans ~4 voxels and its majorant is the densest voxel of
// the 4³ blocks it overlaps (grown by a voxel), so 4096 collisions in one cell need that voxel to be ~500 mean free
// paths thick; and a flight survives each null collision only with probability 1 − σ_t/σ̄. Only extreme densities (density scale 1e8 on a unit cube:
// rays that leave through the outermost 1e-4 of a voxel) reach them. A flight also gives up when
// a SIGINT/SIGTERM arrived (core/cancel.h), checked at its start and every 4096 tentative
// collisions, so both passes stop promptly.
#pragma once

#include "core/cancel.h"
#include "core/rng.h"
#include "media/media.h"

#include <cstdint>

namespace vdbp {

/// Tentative collisions one free flight may propose in one majorant cell, and in all, before it
/// gives up (see the file comment).
constexpr uint32_t kMaxTentativePerCell = 1u << 12;
constexpr uint32_t kMaxTentativeCollisions = 1u << 16;

/// @brief How a free flight ended.
enum class FlightEnd {
    Reached,  ///< it reached tMax (or left the media) without being stopped
    Stopped,  ///< the callback returned false
    GaveUp,   ///< too many tentative collisions (kMaxTentative*), or cancelled
};

namespace detail {
/// The walk behind sampleFreeFlight() and transmittance(): per non-empty majorant cell,
/// `onCell(t0, t1, control) -> bool` first (false stops), then tentative collisions at rate
/// σ̄ − control, each given to `cb(t, mp, rate, control) -> bool`. When kResidual (ratio
/// tracking) the control is the cell's minorant and `mp` is σ_t alone (an RGB: the lookup skips
/// the phase mixture and emission it does not need); else the control is 0 and `mp` the whole
/// MediumPoint.
template <bool kResidual, class OnCell, class Callback>
FlightEnd walkFlight(const Media &media, Media::Accessor &acc, const Ray &ray, double tMin,
                     double tMax, Rng &rng, bool withEmission, OnCell &&onCell, Callback &&cb) {
    if (cancelled()) return FlightEnd::GaveUp;
    MajorantGrid::Iterator it(media.majorants(), ray, tMin, tMax);
    double t0, t1, maj, minorant;
    uint32_t total = 0;
    // The optical depth (at the tracking rate) left to the next tentative collision: one
    // exponential draw per collision, carried across cell boundaries (the rate changes, the
    // distance in optical depth does not), not one per cell crossed. −1: not drawn yet.
    double depthLeft = -1;
    while (it.next(t0, t1, maj, minorant)) {
        if (!(maj > 0)) continue;  // empty cell: skip it whole
        const double control = kResidual ? minorant : 0.0;
        if (!onCell(t0, t1, control)) return FlightEnd::Stopped;
        const double rate = maj - control;
        if (!(rate > 1e-9 * maj)) continue;  // homogeneous cell: the control is all of it
        double t = t0;
        uint32_t inCell = 0;
        for (;;) {
            if (depthLeft < 0) depthLeft = -std::log1p(-rng.uniform());
            if (depthLeft >= (t1 - t) * rate) {  // no collision in the rest of this cell
                depthLeft = std::max(0.0, depthLeft - (t1 - t) * rate);
                break;
            }
            t += depthLeft / rate;
            depthLeft = -1;
            if (++inCell > kMaxTentativePerCell || ++total > kMaxTentativeCollisions)
                return FlightEnd::GaveUp;
            if (total % 4096 == 0 && cancelled()) return FlightEnd::GaveUp;
            if constexpr (kResidual) {
                if (!cb(t, media.sigmaT(ray.at(t), acc), rate, control)) return FlightEnd::Stopped;
            } else {
                const MediumPoint mp = media.sample(ray.at(t), acc, withEmission);
                if (!cb(t, mp, rate, control)) return FlightEnd::Stopped;
            }
        }
    }
    return FlightEnd::Reached;
}
}  // namespace detail

/// Proposes tentative collisions along `ray` (unit direction) in [tMin, tMax].
/// `cb(double t, const MediumPoint &mp, double sigmaMaj) -> bool` returns false to stop.
template <class Callback>
FlightEnd sampleFreeFlight(const Media &media, Media::Accessor &acc, const Ray &ray, double tMin,
                           double tMax, Rng &rng, bool withEmission, Callback &&cb) {
    return detail::walkFlight<false>(
        media, acc, ray, tMin, tMax, rng, withEmission, [](double, double, double) { return true; },
        [&](double t, const MediumPoint &mp, double maj, double) { return cb(t, mp, maj); });
}

/// Transmittance along `ray` over [tMin, tMax] by residual ratio tracking (Novák et al. 2014),
/// unbiased: in each majorant cell the minorant σ_c (majorant_grid.h) is taken out in closed
/// form, e^{−σ_c·Δt}, and only the rest is ratio-tracked, at rate σ̄ − σ_c with weights
/// 1 − (σ_t − σ_c)/(σ̄ − σ_c) — so a homogeneous cell costs no lookups and adds no noise. Russian
/// roulette once the estimate falls below 0.1.
inline RGB transmittance(const Media &media, Media::Accessor &acc, const Ray &ray, double tMin,
                         double tMax, Rng &rng) {
    RGB T(1.0);
    const auto roulette = [&] {
        const double m = T.maxComponent();
        if (m < 0.1) {
            if (!(m > 0) || rng.uniform() >= m) { T = RGB(0.0); return false; }
            T /= m;
        }
        return true;
    };
    const auto onCell = [&](double t0, double t1, double control) {
        if (control > 0) T *= std::exp(-control * (t1 - t0));
        return roulette();
    };
    const auto ratio = [&](double, const RGB &st, double rate, double control) {
        T *= RGB(1.0 - (st.r - control) / rate, 1.0 - (st.g - control) / rate,
                 1.0 - (st.b - control) / rate);
        return roulette();
    };
    const FlightEnd end =
        detail::walkFlight<true>(media, acc, ray, tMin, tMax, rng, false, onCell, ratio);
    if (end == FlightEnd::GaveUp) return RGB(0.0);
    return max(T, RGB(0.0));
}

/// @brief The event chosen at a tentative collision by spectral tracking (Kutz et al. 2017).
enum class Collision { Null, Absorb, Scatter };

/// Chooses absorption / scattering / null collision with probabilities proportional to the
/// throughput-weighted coefficients and updates `beta` so that the estimator stays unbiased
/// for chromatic media (it reduces to classic delta tracking for grey ones).
inline Collision chooseCollision(const MediumPoint &mp, double maj, RGB &beta, double u) {
    const RGB sn(std::max(0.0, maj - mp.sigmaT().r), std::max(0.0, maj - mp.sigmaT().g),
                 std::max(0.0, maj - mp.sigmaT().b));
    const double pa = (mp.sigmaA * beta).average();
    const double ps = (mp.sigmaS * beta).average();
    const double pn = (sn * beta).average();
    const double c = pa + ps + pn;
    if (!(c > 0)) { beta = RGB(0.0); return Collision::Absorb; }
    const double x = u * c;
    if (x < pa) { beta = RGB(0.0); return Collision::Absorb; }
    if (x < pa + ps) { beta *= mp.sigmaS * (c / (maj * ps)); return Collision::Scatter; }
    beta *= sn * (c / (maj * pn));
    return Collision::Null;
}

/// @brief Where spectral tracking ended: a scattering (with the phase function there), an
/// absorption, or the end of the ray (`escaped`). A flight that gave up (FlightEnd::GaveUp) is an
/// absorption: `beta` is 0.
struct RealCollision {
    bool scattered = false, escaped = false;
    Vec3 position;
    PhaseMix phase;
    RGB sigmaS{0.0};  ///< the scattering coefficient there
};

/// Spectral tracking along `ray` in [0, tMax] to the next real collision, updating `beta`.
/// `onTentative(t, mp, maj)` sees every tentative collision first (the path tracer collects
/// emission there); the photon tracer and the path tracer share this walk.
template <class OnTentative>
RealCollision trackToCollision(const Media &media, Media::Accessor &acc, const Ray &ray,
                               double tMax, Rng &rng, bool withEmission, RGB &beta,
                               OnTentative &&onTentative) {
    RealCollision rc;
    const auto spectral = [&](double t, const MediumPoint &mp, double maj) {
        onTentative(t, mp, maj);
        const Collision c = chooseCollision(mp, maj, beta, rng.uniform());
        if (c == Collision::Null) return true;
        if (c == Collision::Scatter) {
            rc.scattered = true;
            rc.position = ray.at(t);
            rc.phase = mp.phase;
            rc.sigmaS = mp.sigmaS;
        }
        return false;
    };
    const FlightEnd end = sampleFreeFlight(media, acc, ray, 0.0, tMax, rng, withEmission, spectral);
    rc.escaped = end == FlightEnd::Reached;
    if (end == FlightEnd::GaveUp) beta = RGB(0.0);
    return rc;
}

}  // namespace vdbp
