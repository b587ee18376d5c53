// vdb_photon — the low-discrepancy points photons leave their sources with.
//
// | parameter      | type   | default | meaning                                                  |
// |----------------|--------|---------|----------------------------------------------------------|
// | photon_sampler | string | "sobol" | "sobol": photon i starts from point i of a 5-D Sobol sequence; "independent": from its own random stream |
//
// Part of a photon map's error at a fixed photon count is frozen noise from how many photon
// paths happen to enter each patch of the medium. Drawing the five numbers that start photon i (the
// source, then the light's position and direction pairs, lights/light.h EmissionSample) from
// point i of a Sobol sequence (Boost.Random's, in its Gray-code order, with the all-zero point
// first so that the first 2^m points are a net) spreads the emitted photons over the lights'
// surfaces and directions evenly instead of in Poisson clumps; the rest of each walk (free
// flights, scattering, roulette) stays on the photon's random stream. Each coordinate is
// XOR-ed with 64 bits from the seed (a random digital shift: every point stays uniform, so the
// map stays unbiased, and the net structure survives), so seeds give independent maps. Point i
// depends only on (seed, i): the map does not depend on the thread count. Measured (
// docs/accuracy.md and performance.md): white furnace at optical depth 100, per-pixel rms
// 0.073 → 0.058 over 4 seeds; half the error of a 2500-photon map; 1–8% lower relMSE on the
// benchmark's cloud and smoke at 50k–2M photons, where pass 2's noise and the kernel's blur
// dominate.
#pragma once

#include <cstdint>
#include <memory>

namespace vdbp {

class EmissionSequence {
public:
    static constexpr int kDims = 5;  ///< the source choice, then EmissionSample's four
    explicit EmissionSequence(uint64_t seed);
    ~EmissionSequence();
    EmissionSequence(const EmissionSequence &) = delete;
    EmissionSequence &operator=(const EmissionSequence &) = delete;

    /// Point `index` of the shifted sequence, each coordinate in [0, 1). Not thread-safe: one
    /// object per thread (construction costs a few microseconds; a point ~0.15 µs).
    void point(uint64_t index, double u[kDims]);

private:
    struct Engine;
    std::unique_ptr<Engine> engine_;
    uint64_t shift_[kDims];
};

}  // namespace vdbp
