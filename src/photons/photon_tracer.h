// vdb_photon — pass 1: trace photons from the lights through the media.
//
// | parameter   | type  | default | meaning                                                |
// |-------------|-------|---------|--------------------------------------------------------|
// | photons     | int64 | 500000  | photons emitted, shared among lights by their power    |
// | max_bounces | int   | 100000  | scattering events per photon at most                   |
// | seed        | int   | 0       | photon i uses the random stream (seed, i)              |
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
// Bounded work (docs/robustness.md): a photon whose power has fallen below a tenth of what it
// left with (chromatic media under spectral tracking) plays Russian roulette, which keeps the
// map unbiased and its photons of similar power; a walk ends after max_bounces scatterings or
// when a free flight gives up (media/free_flight.h). In a dense, barely absorbing medium a photon
// still scatters ~τ² times (up to max_bounces), storing a photon each time: the stored photons
// are counted as they are made, and the pass stops with vdbp::Error(kExitOutOfMemory) once they
// would outgrow the memory left in the budget (core/memory.h). A SIGINT/SIGTERM stops it at the
// next photon or free flight.
#pragma once

#include "lights/light.h"
#include "media/media.h"
#include "photons/photon.h"
#include "photons/volume_emitter.h"

#include <functional>
#include <string>
#include <vector>

namespace vdbp {

struct PhotonPassStats {
    uint64_t emitted = 0;
    uint64_t stored = 0;
    double seconds = 0;
};

class PhotonTracer {
public:
    /// Bytes one stored photon costs at the peak of the pass and of the map built from it, with
    /// a margin: 20 (photon.h) in the concatenated array while the per-block copies (20, trimmed)
    /// are still alive; then 20 + 12 while the map sorts them (Morton codes and a permutation);
    /// then 20 + ~16 (FLANN's row pointer, permutation and nodes; leaves of 32). Measured: 37
    /// bytes a photon at the peak for 1e6 photons (tests/stress/test_stress.cpp,
    /// PhotonMapMemoryMatchesTheEstimate), 36 in the finished map.
    static constexpr uint64_t kBytesPerStoredPhoton = 48;
    /// What a map of `stored` photons needs (the estimate `render` checks before the pass).
    static uint64_t memoryForPhotons(uint64_t stored) { return stored * kBytesPerStoredPhoton; }

    /// `storeFirstScatter[i]`: light i is not sampled by shadow rays in pass 2, so its photons are
    /// stored from their first scattering on (empty = no such light).
    PhotonTracer(const Media &media, const std::vector<const Light *> &lights,
                 const VolumeEmitter *emitter, int maxBounces,
                 std::vector<bool> storeFirstScatter = {});

    /// Total power of all sources (what the photons carry between them).
    RGB totalPower() const;
    /// Traces `count` photons; `progress(done, total)` is called from worker threads. Returns
    /// early (with what was stored so far) when cancelled (core/cancel.h): the caller throws.
    /// @throw vdbp::Error(kExitOutOfMemory) when the stored photons would need more than
    ///        availableMemoryBytes() had at the start (core/memory.h).
    std::vector<Photon> trace(uint64_t count, uint64_t seed, PhotonPassStats &stats,
                              const std::function<void(uint64_t, uint64_t)> &progress) const;

private:
    void traceOne(uint64_t index, uint64_t count, uint64_t seed, Media::Accessor &acc,
                  std::vector<Photon> &out) const;
    /// The one-line error for a pass stopped by the memory budget.
    static std::string outOfMemoryMessage(uint64_t stored, uint64_t traced, uint64_t count,
                                          uint64_t available, int maxBounces);

    const Media &media_;
    std::vector<const Light *> lights_;
    const VolumeEmitter *emitter_;
    int maxBounces_;
    std::vector<bool> storeFirst_;
    Vec3 origin_;  ///< stored positions are relative to it (photonOrigin())
    std::vector<double> sourceCdf_;  ///< lights first, then the emitter
    double totalWeight_ = 0;
};

}  // namespace vdbp
