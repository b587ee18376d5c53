// vdb_photon — a distant light's optical depth through the media, tabulated once a frame.
//
// | parameter            | type   | default | meaning                                            |
// |----------------------|--------|---------|----------------------------------------------------|
// | shadow_cache         | bool   | false   | render.shadow_cache: directional lights' shadow rays read this table (photon and single integrators; never the path tracer) |
// | shadow_cache_spacing | double | 1       | render.shadow_cache_spacing: node spacing, in voxels of the finest volume |
// | memory budget        | 1/16 of --max-memory, or of the machine's memory without one | the spacing grows until the table fits, up to twice the setting; beyond, no table (shadow rays) |
//
// A shadow ray towards a directional light crosses the media along one fixed direction, so the
// optical depth to the light, τ(p) = ∫₀^∞ σ_t(p + s·ωᵢ) ds, is one smooth field for the whole
// frame. The table holds it on a lattice aligned with the light: columns along the direction the
// light travels, each integrated once from the side facing the light (Simpson's rule on every
// interval of one spacing, σ_t looked up only in non-empty majorant cells). A lookup is one
// trilinear interpolation of τ, then e^{−τ}: in place of a ratio-tracked shadow ray (~8 density
// lookups and a walk of the majorant grid on the benchmark smoke), and without its noise.
//
// It is biased: τ between lattice nodes is interpolated, so a density edge narrower than a
// spacing is blurred in the shadow it casts (by half a spacing at most), and along a column the
// linear interpolation overestimates τ in the interval where the column enters the medium (τ
// is 0, then rises: convex), which darkens the lit surface where σ_t·spacing is large. Measured:
// tests/media/test_shadow_cache.cpp and docs/accuracy.md; on the Blender smoke (σ_t·voxel up to
// ~2) the single-scattering image's mean is 4% low with the sun alone, 1% with sun and sky
// (tools/bench_single.py, session 10), hence off by default. The fix to try: store σ_t with τ at
// each node and interpolate along the light by cubic Hermite. The path tracer, the reference,
// never uses it. Deterministic: each column is integrated on its own, so
// the table does not depend on the thread count.
#pragma once

#include "core/math.h"
#include "media/media.h"

#include <cstdint>
#include <memory>
#include <vector>

namespace vdbp {

class ShadowCache {
public:
    /// The table for light travelling along `travelDir` through `media`, nodes `spacing` world
    /// units apart, or coarser (up to `maxSpacing`) until it fits `budgetBytes`; null when the
    /// media are empty or no table up to `maxSpacing` fits (the caller's shadow rays then).
    /// Built with the calling thread's TBB arena.
    static std::unique_ptr<ShadowCache> build(const Media &media, const Vec3 &travelDir, double spacing,
                                              uint64_t budgetBytes, double maxSpacing = kInfinity);
    /// The bytes of the table build() would make at `spacing` (before any coarsening).
    static double bytesAt(const Media &media, const Vec3 &travelDir, double spacing);

    /// Optical depth from p to the light (per channel); 0 outside the media's shadow.
    RGB opticalDepth(const Vec3 &p) const;
    RGB transmittance(const Vec3 &p) const { return exp(opticalDepth(p) * -1.0); }

    double spacing() const { return h_; }
    size_t nodes() const { return size_t(n_[0]) * n_[1] * n_[2]; }
    uint64_t bytes() const { return uint64_t(tau_.size()) * sizeof(float); }
    uint64_t lookups() const { return lookups_; }  ///< σ_t lookups the build made
    double seconds() const { return seconds_; }

private:
    ShadowCache() = default;
    size_t node(int i, int j, int k) const { return ((size_t(j) * n_[0] + i) * n_[2] + k) * 3; }

    Vec3 origin_{0, 0, 0};          ///< node (0, 0, 0)
    Vec3 axis_[3];                  ///< u, v, and w = the direction the light travels
    double h_ = 1, invH_ = 1;
    int n_[3] = {0, 0, 0};
    std::vector<float> tau_;        ///< RGB per node, each column (fixed i, j) contiguous in k
    uint64_t lookups_ = 0;
    double seconds_ = 0;
};

}  // namespace vdbp
