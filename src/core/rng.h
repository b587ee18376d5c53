// vdb_photon — deterministic random numbers.
//
// Every sample stream is keyed by what it belongs to (pixel, sample index, photon index) and the
// user's seed, never by the thread that happens to run it: the same seed gives the same image
// whatever the thread count.
#pragma once

#include <cstdint>

namespace vdbp {

/// 64-bit finaliser (SplitMix64 / Stafford variant 13).
inline uint64_t mix64(uint64_t x) {
    x ^= x >> 30; x *= 0xbf58476d1ce4e5b9ULL;
    x ^= x >> 27; x *= 0x94d049bb133111ebULL;
    x ^= x >> 31;
    return x;
}

/// @brief PCG32 (O'Neill 2014): small state, good statistics, cheap to seed per sample.
class Rng {
public:
    Rng() : Rng(0, 0) {}
    /// Stream keyed by (seed, a, b): e.g. (user seed, pixel index, sample index).
    Rng(uint64_t seed, uint64_t a, uint64_t b = 0) {
        state_ = 0;
        inc_ = (mix64(seed * 0x9e3779b97f4a7c15ULL + a) << 1u) | 1u;
        next();
        state_ += mix64(b + 0x632be59bd9b4e019ULL * (a + 1) + seed);
        next();
    }
    uint32_t next() {
        const uint64_t old = state_;
        state_ = old * 6364136223846793005ULL + inc_;
        const uint32_t xorshifted = uint32_t(((old >> 18u) ^ old) >> 27u);
        const uint32_t rot = uint32_t(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((-rot) & 31));
    }
    /// Uniform in [0, 1), 53 random bits.
    double uniform() {
        const uint64_t hi = next(), lo = next();
        return double(((hi << 32) | lo) >> 11) * 0x1.0p-53;
    }

private:
    uint64_t state_, inc_;
};

}  // namespace vdbp
