// vdb_photon — pass 1: trace photons from the lights through the media.
//
// | parameter   | type  | default | meaning                                                |
// |-------------|-------|---------|--------------------------------------------------------|
// | photons     | int64 | 500000  | photons emitted, shared among lights by their power    |
// | max_bounces | int   | 100000  | scattering events per photon at most                   |
// | seed        | int   | 0       | photon i uses the random stream (seed, i)              |
// | photon_store_probability | number or "auto" | auto | (0, 1]: each volume photon is stored with this probability, its power divided by it |
// | photon_sampler | string | "sobol" | where photons start: point i of a Sobol sequence, or "independent" (photons/emission_sequence.h) |
//
// Lights (and emissive volumes) emit in proportion to their power. Free flight is spectral
// tracking on the shared majorant walk; at every real collision the photon is absorbed or
// scattered (Russian roulette on the albedo), and scattered photons take a new HG direction.
// A photon is stored at every scattering event except the first one of a photon from a light
// (single scattering is computed by shadow rays in pass 2); photons born in an emissive
// volume are stored from their first scattering on, since pass 2 sees emission only directly.
// Three named steps (Tungsten's): per-block buffers without locks → concatenation in block
// order (deterministic) → FLANN index (PhotonMap).
//
// Surfaces (src/surfaces/, set by setSurfaces): a photon's free flight ends at the nearest
// surface. Occluders absorb it; specular surfaces (mirror, dielectric) reflect or refract it;
// diffuse surfaces store it in one of Jensen's two surface maps — the caustic map when every
// event so far was specular (L S+ D), the global map when it scattered in the medium or
// bounced off a diffuse surface before (a light's photon arriving directly is not stored:
// pass 2 computes direct light by shadow rays) — then reflect it by Russian roulette on the
// albedo and cosine sampling. A medium collision after specular surfaces only (L S+ V, the
// volume caustic) is stored in the volume map like any other indirect photon: pass 2's shadow
// rays cannot see light through glass, so these photons are the caustic, and the volume
// map's k-nearest estimate shrinks its radius where they crowd (the focus stays sharp).
//
// Thinning (render.photon_store_probability): in a dense, barely absorbing medium a photon
// scatters hundreds of times, one mean free path apart, and storing every collision fills the
// map with strongly correlated photons (τ 100: ~40 per emitted photon; τ 1000: hundreds), which
// cost memory and kd-tree time but add little information: a pixel's noise is set by the number
// of independent photon paths near it (docs/accuracy.md). Each volume-map store is kept with
// probability q and its power divided by q, so the map stays unbiased; the coin is a hash of
// (seed, photon, bounce), not a draw from the photon's stream, so the paths themselves — and,
// with q = 1, the map — are the same whatever q. "auto" traces a pilot of the first photons
// (pilotPhotons(): 1/8 of them, 1024 … 4096, fewer once it has counted 4M stores) without
// storing, counts their volume stores per photon m, and takes
// q = min(1, kAutoStoresPerPhoton / m): ordinary scenes (m ~ 1–2) keep q = 1 and are unchanged;
// the pilot depends only on the seed and the scene, so q (and the map) does not depend on the
// thread count. Surface photons are never thinned.
//
// Bounded work (docs/robustness.md): a photon whose power has fallen below a tenth of what it
// left with (chromatic media under spectral tracking) plays Russian roulette, which keeps the
// map unbiased and its photons of similar power; a walk ends after max_bounces scatterings or
// when a free flight gives up (media/free_flight.h). In a dense, barely absorbing medium a photon
// still scatters ~τ² times (up to max_bounces), storing a photon each time: the stored photons
// are counted as they are made, and the pass stops with vdbp::Error(kExitOutOfMemory) once they
// would outgrow the memory left in the budget (core/memory.h); with "auto", a pass the pilot
// shows would need well over the budget (kPilotRefusalFactor) is refused before it starts. A SIGINT/SIGTERM stops it at the
// next photon or free flight.
#pragma once

#include "lights/light.h"
#include "media/media.h"
#include "photons/emission_sequence.h"
#include "photons/photon.h"
#include "photons/volume_emitter.h"

#include <algorithm>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace vdbp {

class SurfaceScene;

/// @brief Photons stored on diffuse surfaces: Jensen's caustic map (L S+ D) and global map
/// (every other indirect path ending on a diffuse surface).
struct SurfacePhotonLists {
    std::vector<Photon> caustic, global;
};

struct PhotonPassStats {
    uint64_t emitted = 0;
    uint64_t stored = 0;
    double seconds = 0;
    double storeProbability = 1;  ///< q of the volume map's stores (resolved when "auto")
    bool storeProbabilityAuto = false;
};

class PhotonTracer {
public:
    /// Bytes one stored photon costs at the peak of the pass and of the map built from it, with
    /// a margin: 18 (photon.h) in the concatenated array while the per-block copies (18, trimmed)
    /// are freed; 18 + 12 while the map sorts them (Morton codes, permutation); then 18 + ~13.5
    /// (FLANN's row pointer 8, permutation 4, nodes ~1.4 at leaves of 96). Measured: 31.5 in the
    /// finished map (heap and peak-RSS slope of map builds, docs/performance.md); the pass and
    /// map together peak at 33–36 from run to run (tests/stress PhotonMapMemoryMatchesTheEstimate,
    /// 995k photons; how the workers' per-block buffers fall in malloc's arenas).
    static constexpr uint64_t kBytesPerStoredPhoton = 40;
    /// What a map of `stored` photons needs (the estimate `render` checks before the pass).
    static uint64_t memoryForPhotons(uint64_t stored) { return stored * kBytesPerStoredPhoton; }

    /// `storeFirstScatter[i]`: light i is not sampled by shadow rays in pass 2, so its photons are
    /// stored from their first scattering on (empty = no such light).
    PhotonTracer(const Media &media, const std::vector<const Light *> &lights,
                 const VolumeEmitter *emitter, int maxBounces,
                 std::vector<bool> storeFirstScatter = {});

    /// Surfaces photons meet (null: none, the media only). Photons of distant lights start
    /// `pullBack` farther back along their ray, so that surfaces outside the bounds the lights
    /// were prepared with (a window wall) still stand between them and the light.
    void setSurfaces(const SurfaceScene *surfaces, double pullBack = 0) {
        surfaces_ = surfaces;
        pullBack_ = pullBack;
    }

    /// Volume photons kept per emitted photon that "auto" aims at (see the file comment).
    static constexpr double kAutoStoresPerPhoton = 8;
    /// Photons in the "auto" pilot: an eighth of the pass, at least 1024 (or all), at most 4096.
    /// (Collisions a photon are heavy-tailed in a dense medium: at τ 1000 a pilot of 256 photons
    /// put the kept photons a photon anywhere in 4 … 43.)
    static uint64_t pilotPhotons(uint64_t count) {
        return std::min(std::max(count / 8, std::min<uint64_t>(count, 1024)), uint64_t(4096));
    }
    /// The pilot stops (after a chunk of 64 photons) once it has counted this many volume stores:
    /// ~1–2 CPU s of free flights, so that walks of max_bounces collisions in a very dense medium
    /// do not make the pilot a pass of its own.
    static constexpr uint64_t kPilotCollisions = uint64_t(1) << 22;
    /// Volume photons stored with probability `q` in (0, 1], or, for q <= 0, "auto".
    void setStoreProbability(double q) { storeProbability_ = q; }
    /// Photons start from a Sobol sequence (the default) or from their own random streams
    /// (photons/emission_sequence.h).
    void setSobol(bool sobol) { sobol_ = sobol; }

    /// Total power of all sources (what the photons carry between them).
    RGB totalPower() const;
    /// Traces `count` photons; `progress(done, total)` is called from worker threads. Returns
    /// early (with what was stored so far) when cancelled (core/cancel.h): the caller throws.
    /// @throw vdbp::Error(kExitOutOfMemory) when the stored photons would need more than
    ///        availableMemoryBytes() had at the start (core/memory.h).
    /// Surface photons go to `surface` (dropped when it is null).
    std::vector<Photon> trace(uint64_t count, uint64_t seed, PhotonPassStats &stats,
                              const std::function<void(uint64_t, uint64_t)> &progress,
                              SurfacePhotonLists *surface = nullptr) const;

private:
    /// One photon's walk. `out` null: count its volume stores in `countOnly` instead (the pilot).
    /// `sequence`: where its emission comes from (null: its random stream).
    void traceOne(uint64_t index, uint64_t count, uint64_t seed, EmissionSequence *sequence,
                  Media::Accessor &acc, std::vector<Photon> *out, SurfacePhotonLists &surface, double storeQ,
                  uint64_t *countOnly = nullptr) const;
    /// "auto": q from a pilot of the first photons (see the file comment); `perPhoton` gets the
    /// pilot's volume stores per photon before thinning (0 without a pilot).
    double autoStoreProbability(uint64_t count, uint64_t seed, double &perPhoton) const;
    /// A stored photon; `key` seeds the rounding dither of its power (photon.h).
    Photon makePhoton(const Vec3 &pos, const Vec3 &dir, const RGB &power, uint64_t key) const;
    /// The pass is refused before it starts when the pilot's stores per photon, thinned, put the
    /// map at more than this many times what the budget leaves (the pilot's estimate varies by
    /// ~±20% in dense media: a pass near the budget runs, and stops if it outgrows it).
    static constexpr double kPilotRefusalFactor = 1.5;
    /// The one-line error for a pass the pilot shows would outgrow the budget.
    static std::string pilotOutOfMemoryMessage(double perPhoton, double q, uint64_t count,
                                               uint64_t available);
    /// The one-line error for a pass stopped by the memory budget.
    static std::string outOfMemoryMessage(uint64_t stored, uint64_t traced, uint64_t count,
                                          uint64_t available, int maxBounces);

    const Media &media_;
    std::vector<const Light *> lights_;
    const VolumeEmitter *emitter_;
    const SurfaceScene *surfaces_ = nullptr;
    double pullBack_ = 0;
    int maxBounces_;
    std::vector<bool> storeFirst_;
    Vec3 origin_;  ///< stored positions are relative to it (photonOrigin())
    std::vector<double> sourceCdf_;  ///< lights first, then the emitter
    double totalWeight_ = 0;
    double storeProbability_ = 1;  ///< <= 0: "auto"
    bool sobol_ = true;
};

}  // namespace vdbp
