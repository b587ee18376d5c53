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
#pragma once

#include "lights/light.h"
#include "media/media.h"
#include "photons/photon.h"
#include "photons/volume_emitter.h"

#include <functional>
#include <vector>

namespace vdbp {

struct PhotonPassStats {
    uint64_t emitted = 0;
    uint64_t stored = 0;
    double seconds = 0;
};

class PhotonTracer {
public:
    /// `storeFirstScatter[i]`: light i is not sampled by shadow rays in pass 2, so its photons are
    /// stored from their first scattering on (empty = no such light).
    PhotonTracer(const Media &media, const std::vector<const Light *> &lights,
                 const VolumeEmitter *emitter, int maxBounces,
                 std::vector<bool> storeFirstScatter = {});

    /// Total power of all sources (what the photons carry between them).
    RGB totalPower() const;
    /// Traces `count` photons; `progress(done, total)` is called from worker threads.
    std::vector<Photon> trace(uint64_t count, uint64_t seed, PhotonPassStats &stats,
                              const std::function<void(uint64_t, uint64_t)> &progress) const;

private:
    void traceOne(uint64_t index, uint64_t count, uint64_t seed, Media::Accessor &acc,
                  std::vector<Photon> &out) const;

    const Media &media_;
    std::vector<const Light *> lights_;
    const VolumeEmitter *emitter_;
    int maxBounces_;
    std::vector<bool> storeFirst_;
    std::vector<double> sourceCdf_;  ///< lights first, then the emitter
    double totalWeight_ = 0;
};

}  // namespace vdbp
