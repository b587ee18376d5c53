// vdb_photon — a distant light's optical depth through the media, tabulated once a frame.
//
// | parameter            | type   | default | meaning                                            |
// |----------------------|--------|---------|----------------------------------------------------|
// | shadow_cache         | bool   | true    | render.shadow_cache: directional lights' shadow rays read this table (photon and single integrators; never the path tracer) |
// | shadow_cache_spacing | double | 1       | render.shadow_cache_spacing: node spacing, in voxels of the finest volume |
// | memory budget        | 1/16 of --max-memory, or of the machine's memory without one | the spacing grows until the table fits, up to twice the setting; beyond, no table (shadow rays) |
//
// A shadow ray towards a directional light crosses the media along one fixed direction, so the
// optical depth to the light, τ(p) = ∫₀^∞ σ_t(p + s·ωᵢ) ds, is one smooth field for the whole
// frame. The table holds it on a lattice aligned with the light: columns along the direction the
// light travels, each integrated once from the side facing the light (Simpson's rule on every
// interval of one spacing, σ_t looked up only in non-empty majorant cells). A lookup takes τ on
// the lattice plane just on the light's side of p, bicubic (Catmull–Rom) across the 4×4 columns
// around p and limited to the range of the 2×2 that enclose it, and adds the last stretch from
// that plane to p (at most one spacing) by two-point Gauss–Legendre: two σ_t lookups and e^{−τ},
// in place of a ratio-tracked shadow ray (~8 density lookups and a walk of the majorant grid on
// the benchmark smoke), and without its noise.
//
// It is biased across the light: τ between columns is interpolated, so a density edge narrower
// than a spacing is blurred in the shadow it casts. Bilinear interpolation
// overestimated τ where it is convex across the columns — the lit side of a puff — and on the
// Blender smoke, whose τ changes by up to ~2 from one column to the next, T weighted by σ_t·T
// over the medium was 2.3% low at a spacing of one voxel, 0.6% at half (the sun-lit single
// scattering 2.8% dark). The limited Catmull–Rom reads −0.32% and −0.008% there
// (tests/media/test_shadow_cache.cpp, WeightedBias…); the limiter keeps it from overshooting
// past a shadow's edge and τ from going negative.
//
// Along the light the last stretch is integrated at p itself. Interpolating τ along the column
// too (the first version) overestimated it just inside a lit surface (τ is 0, then rises:
// convex) by up to σ_t·spacing/4 and read the smoke's sun-lit single scattering 4.2% dark
// (σ_t·voxel up to ~2; tools/bench_single.py). Measured: tests/media/
// test_shadow_cache.cpp and docs/accuracy.md. The path tracer, the reference, never uses it.
// Deterministic: each column is integrated on its own, so the table does not depend on the
// thread count.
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

    /// Optical depth from p to the light (per channel); 0 outside the media's shadow. Two σ_t
    /// lookups through `acc` (the last stretch to p, see the file comment).
    RGB opticalDepth(const Vec3 &p, Media::Accessor &acc) const;
    RGB transmittance(const Vec3 &p, Media::Accessor &acc) const { return exp(opticalDepth(p, acc) * -1.0); }

    double spacing() const { return h_; }
    size_t nodes() const { return size_t(n_[0]) * n_[1] * n_[2]; }
    uint64_t bytes() const { return uint64_t(nodes()) * 3 * sizeof(float); }
    uint64_t lookups() const { return lookups_; }  ///< σ_t lookups the build made
    double seconds() const { return seconds_; }

private:
    ShadowCache() = default;
    /// τ on plane k at (i + fx, j + fy) in node units, interpolated across the columns.
    RGB acrossColumns(int k, int i, int j, double fx, double fy) const;
    /// Plane-major: the 4×4 columns a lookup reads on one plane lie in four short runs.
    size_t node(int i, int j, int k) const { return ((size_t(k) * n_[1] + j) * n_[0] + i) * 3; }

    const Media *media_ = nullptr;  ///< what the table was built from (it must outlive the table)
    Vec3 origin_{0, 0, 0};          ///< node (0, 0, 0)
    Vec3 axis_[3];                  ///< u, v, and w = the direction the light travels
    double h_ = 1, invH_ = 1;
    int n_[3] = {0, 0, 0};
    /// RGB per node, each plane (fixed k) contiguous in i, then j. Allocated uninitialised: the
    /// build's threads write every node (the first touch of its pages in parallel, no serial
    /// zero fill).
    std::unique_ptr<float[]> tau_;
    uint64_t lookups_ = 0;
    double seconds_ = 0;
};

}  // namespace vdbp
