// vdb_photon — pass 1: trace photons from the lights through the media.
//
// | parameter   | type  | default | meaning                                                |
// |-------------|-------|---------|--------------------------------------------------------|
// | photons     | int64 | 500000  | photons stored, volume and surface maps (traceStored)  |
// | max_bounces | int   | 100000  | scattering events per photon at most                   |
// | seed        | int   | 0       | photon i uses the random stream (seed, i)              |
// | photon_store_probability | number or "auto" | auto | (0, 1]: each volume photon is stored with this probability, its power divided by it |
// | photon_sampler | string | "sobol" | where photons start: point i of a Sobol sequence, or "independent" (photons/emission_sequence.h) |
//
// Lights (and emissive volumes) emit in proportion to their power, each only towards what it must
// reach (lights/light.h, "Aiming"). Free flight is spectral tracking on the shared majorant walk;
// at every real collision the photon is absorbed or scattered (Russian roulette on the albedo), and
// scattered photons take a new HG direction. A photon is stored at every scattering event except
// the first one of a photon from a light (single scattering is computed by shadow rays in pass 2);
// photons born in an emissive volume are stored from their first scattering on, since pass 2 sees
// emission only directly. Three named steps (Tungsten's): per-block buffers without locks →
// concatenation in block order (deterministic) → FLANN index (PhotonMap).
//
// The budget (traceStored): `photons` is how many photons the maps should hold, not how many leave
// the lights, so that a map's density follows what was asked whether the light sits beside the
// medium or far from it, and whether the medium is thin or dense. A pilot (the first photons of the
// pass, traced without storing, see below) measures the stores m an emitted photon makes (volume
// stores thinned by q, plus surface stores), and the pass emits round(photons / m), clamped to
// [min(photons, kMinEmitted), kMaxEmittedPerStored · photons]. The cap keeps a nearly transparent
// medium (m → 0) from turning pass 1 into an unbounded search; it then stores fewer than asked and
// the summary says so. The floor keeps a map from being the walks of a few photons that each store
// very many (a store probability set by hand in a dense medium). The photons' power is divided by
// the count emitted, so the map is unbiased whatever the pilot found; the pilot decides only how
// many photons there are.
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
// Thinning (render.photon_store_probability): in a dense, barely absorbing medium a photon scatters
// hundreds of times, one mean free path apart, and storing every collision fills the map with
// strongly correlated photons (τ 100: ~40 per emitted photon; τ 1000: hundreds), which cost memory
// and kd-tree time but add little information: a pixel's noise is set by the number of independent
// photon paths near it (docs/accuracy.md). Each volume-map store is kept with probability q and its
// power divided by q, so the map stays unbiased; the coin is a hash of (seed, photon, bounce), not
// a draw from the photon's stream, so the paths themselves — and, with q = 1, the map — are the
// same whatever q. "auto" takes q = min(1, kAutoStoresPerPhoton / m), m the pilot's volume stores
// per photon: ordinary scenes (m ~ 1–2) keep q = 1 and are unchanged; with a stored budget, q
// decides how many independent walks share it (~8 stores each in a dense medium).
// The pilot: the first photons of the pass itself (the same streams) traced without storing,
// in chunks of kPilotChunk photons that each thread count splits the same way, summing integer
// counts, so it — and the count emitted, q and the map — depend only on the seed and the scene,
// not on the thread count. With a stored budget it goes on until the mean stores per photon is
// known to kPilotRelError (its standard error, from the chunks' sums of squares) after at least
// kPilotMinPhotons photons, or until it has traced as many photons as the pass would emit by its
// estimate so far, kPilotMaxPhotons (or the cap), or kPilotCollisions; with an emitted count
// (trace) it is pilotPhotons(count) photons and only runs for "auto".
//
// Bounded work (docs/robustness.md): a photon whose power has fallen below a tenth of what it
// left with (chromatic media under spectral tracking) plays Russian roulette, which keeps the
// map unbiased and its photons of similar power; a walk ends after max_bounces scatterings or
// when a free flight gives up (media/free_flight.h). In a dense, barely absorbing medium a photon
// still scatters ~τ² times (up to max_bounces), storing a photon each time: the stored photons
// are counted as they are made, and the pass stops with vdbp::Error(kExitOutOfMemory) once they
// would outgrow the memory left in the budget (core/memory.h); a pass the pilot shows would need
// well over the budget (kPilotRefusalFactor) is refused before it starts. A SIGINT/SIGTERM stops
// it at the next photon or free flight.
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
    uint64_t target = 0;          ///< stored photons asked for (traceStored; 0: a count emitted)
    uint64_t pilotPhotons = 0;    ///< photons the pilot traced (0: no pilot)
    double pilotStoresPerPhoton = 0;  ///< what the pilot measured, thinned, volume and surfaces
    /// The emitted count met the cap (a thin medium: fewer stored than asked) or the floor.
    bool emissionCapped = false, emissionFloored = false;
    /// Scatterings in the media of the pass's photons: each photon's first, and all after it.
    uint64_t firstScatterings = 0, laterScatterings = 0;
    /// The share of the light scattered in the media that had scattered before: laterScatterings
    /// over all (0 when nothing scattered). Pass 2 decides the final gather by it.
    double multipleScatteringShare() const {
        const uint64_t all = firstScatterings + laterScatterings;
        return all ? double(laterScatterings) / double(all) : 0.0;
    }
};

/// @brief How many photons a stored budget emits, and what the pilot measured to decide it.
struct PhotonBudget {
    uint64_t emit = 0;             ///< photons to emit
    double storeProbability = 1;   ///< q of the volume map's stores
    uint64_t pilotPhotons = 0;     ///< photons the pilot traced
    double volumePerPhoton = 0;    ///< the pilot's volume stores a photon, before thinning
    double surfacePerPhoton = 0;   ///< the pilot's surface stores a photon (never thinned)
    bool capped = false, floored = false;
    /// Stores an emitted photon makes, thinned: volumePerPhoton · q + surfacePerPhoton.
    double storesPerPhoton() const { return volumePerPhoton * storeProbability + surfacePerPhoton; }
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
    /// Photons in the pilot of an emitted count (trace, "auto"): an eighth of the pass, at least
    /// 1024 (or all), at most 4096. (Collisions a photon are heavy-tailed in a dense medium: at
    /// τ 1000 a pilot of 256 photons put the kept photons a photon anywhere in 4 … 43.)
    static uint64_t pilotPhotons(uint64_t count) {
        return std::min(std::max(count / 8, std::min<uint64_t>(count, 1024)), uint64_t(4096));
    }
    /// The pilot stops (after a chunk) once it has counted this many volume stores: ~1–2 CPU s
    /// of free flights, so that walks of max_bounces collisions in a very dense medium do not
    /// make the pilot a pass of its own.
    static constexpr uint64_t kPilotCollisions = uint64_t(1) << 22;
    /// The pilot's chunk: photons traced in parallel between two looks at its counts (fewer
    /// for a budget of fewer than 8 · 64 photons: see pilot()).
    static constexpr uint64_t kPilotChunk = 64;
    /// A stored budget's pilot stops once the standard error of its stores a photon is this
    /// fraction of their mean (the stored count then lands within ~±2% of the budget at one
    /// sigma where the stores a photon are light-tailed) and it has traced kPilotMinPhotons, …
    static constexpr double kPilotRelError = 0.02;
    static constexpr uint64_t kPilotMinPhotons = 1024;
    /// … or once it has traced as many photons as the pass would emit by its estimate so far (in a
    /// dense medium with a small budget: at 20000 asked at τ 100, a pilot of half the pass's 2500
    /// photons put the map at −11%, the whole at +1%), kPilotCollisions volume collisions, or this
    /// many (a thin medium, where most photons store nothing: 2% needs ~1 / (0.02² m) photons, 25k
    /// at m = 0.1; the cap ends the pass itself at 8 · photons).
    static constexpr uint64_t kPilotMaxPhotons = 65536;
    /// A stored budget emits at most this many photons per photon asked for: a nearly
    /// transparent medium stores almost nothing, and pass 1 stays bounded. Measured on the
    /// Blender smoke (sun-lit, 200k asked, 2 threads): σ_s 19.8 stores 1.2 a photon, 200k in
    /// 1.05 s; σ_s 2, 0.5, 0.1 store 0.06, 0.005, 8e-5 a photon and, capped at 1.6M emitted,
    /// take 2.9, 2.3, 1.5 s: a capped pass costs 1.5–3 times an ordinary one, and where it binds
    /// multiple scattering (what the map holds) is a small part of the light.
    static constexpr double kMaxEmittedPerStored = 8;
    /// … and at least this many (or as many as asked for, if fewer): a map of fewer independent
    /// walks is a few blotches however many photons it stores. With "auto" thinning a photon
    /// stores at most ~8 in the volume plus one a diffuse bounce on surfaces, so the floor binds
    /// only for budgets of a few thousand or less, or where the store probability is set by hand
    /// in a dense medium (q = 1 at τ 100: ~40 a photon); the map then holds more than asked.
    static constexpr uint64_t kMinEmitted = 256;
    /// Volume photons stored with probability `q` in (0, 1], or, for q <= 0, "auto".
    void setStoreProbability(double q) { storeProbability_ = q; }
    /// Photons start from a Sobol sequence (the default) or from their own random streams
    /// (photons/emission_sequence.h).
    void setSobol(bool sobol) { sobol_ = sobol; }

    /// Total power of all sources (what the photons carry between them).
    RGB totalPower() const;
    /// Whether trace() has anything to do: a source with power, and media or surfaces.
    bool hasWork() const;
    /// The pilot of a stored budget and the count it leads to (see the file comment).
    PhotonBudget budgetForStored(uint64_t stored, uint64_t seed) const;
    /// Pass 1 with a stored budget: about `stored` photons in the volume and surface maps
    /// (budgetForStored, then trace of its count with its q). Like trace otherwise.
    std::vector<Photon> traceStored(uint64_t stored, uint64_t seed, PhotonPassStats &stats,
                                    const std::function<void(uint64_t, uint64_t)> &progress,
                                    SurfacePhotonLists *surface = nullptr) const;
    /// Emits `count` photons; `progress(done, total)` is called from worker threads. Returns
    /// early (with what was stored so far) when cancelled (core/cancel.h): the caller throws.
    /// @throw vdbp::Error(kExitOutOfMemory) when the stored photons would need more than
    ///        availableMemoryBytes() had at the start (core/memory.h).
    /// Surface photons go to `surface` (dropped when it is null).
    std::vector<Photon> trace(uint64_t count, uint64_t seed, PhotonPassStats &stats,
                              const std::function<void(uint64_t, uint64_t)> &progress,
                              SurfacePhotonLists *surface = nullptr) const;

private:
    /// What a pilot counted: photons, their volume stores (before thinning) and surface stores,
    /// and the sum of squares of each photon's total, for the standard error of the mean.
    struct PilotCounts {
        uint64_t photons = 0, volume = 0, surface = 0;
        double sumSquares = 0;
        double volumePerPhoton() const {
            return photons ? double(volume) / double(photons) : 0.0;
        }
        double surfacePerPhoton() const {
            return photons ? double(surface) / double(photons) : 0.0;
        }
        /// The standard error of the stores a photon over their mean (infinite before 2 photons).
        double relativeError() const;
    };
    /// One photon's walk. `out` null: count its stores in `counts` instead (the pilot).
    /// `sequence`: where its emission comes from (null: its random stream).
    /// Scatterings counted by traceOne (PhotonPassStats::firstScatterings, laterScatterings).
    struct ScatterCounts {
        uint64_t first = 0, later = 0;
    };
    void traceOne(uint64_t index, uint64_t count, uint64_t seed, EmissionSequence *sequence,
                  Media::Accessor &acc, std::vector<Photon> *out, SurfacePhotonLists &surface, double storeQ,
                  PilotCounts *counts = nullptr, ScatterCounts *scatters = nullptr) const;
    /// The first photons traced without storing, in chunks of at most `chunk`, until
    /// `maxPhotons` or kPilotCollisions; with a stored budget (`stored` > 0) also once it has
    /// kPilotMinPhotons and a relative standard error below kPilotRelError, or as many photons
    /// as budgetCount() would emit for its counts so far (see the file comment).
    PilotCounts pilot(uint64_t maxPhotons, uint64_t chunk, uint64_t stored, uint64_t seed) const;
    /// The count a stored budget emits for the pilot's counts `c`: round(stored / m) within
    /// [the floor, the cap] (see the file comment); fills b's q, pilot figures and flags.
    PhotonBudget budgetCount(uint64_t stored, const PilotCounts &c) const;
    /// q for the pilot's volume stores a photon: the set one, or "auto"'s.
    double storeProbabilityFor(double volumePerPhoton) const;
    /// The pass itself: emits b.emit photons with b.storeProbability; the pilot's stores a
    /// photon (b) decide the memory refusal.
    std::vector<Photon> traceEmitted(const PhotonBudget &b, uint64_t seed, PhotonPassStats &stats,
                                     const std::function<void(uint64_t, uint64_t)> &progress,
                                     SurfacePhotonLists *surface) const;
    /// A stored photon; `key` seeds the rounding dither of its power (photon.h).
    Photon makePhoton(const Vec3 &pos, const Vec3 &dir, const RGB &power, uint64_t key) const;
    /// The pass is refused before it starts when the pilot's stores per photon, thinned, put the
    /// map at more than this many times what the budget leaves (the pilot's estimate varies by
    /// ~±20% in dense media: a pass near the budget runs, and stops if it outgrows it).
    static constexpr double kPilotRefusalFactor = 1.5;
    /// The one-line error for a pass the pilot shows would outgrow the budget.
    static std::string pilotOutOfMemoryMessage(const PhotonBudget &b, uint64_t available);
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
