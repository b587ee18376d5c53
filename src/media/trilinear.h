// vdb_photon — trilinear interpolation of a float grid, shared by the tree and the dense copy.
//
// Density lookups are a third to a half of every render (docs/performance.md, "Profile"), and
// most of one lookup was the interpolation itself: openvdb::tools::BoxSampler rounds each of
// its seven lerps to float and back, a float→double→float chain three lerps deep (~66 cycles of
// latency). trilinear() lerps in the same order (z, then y, then x) in double throughout (~40
// cycles), within a float rounding of BoxSampler's value. Both lookup paths below use it, so an
// image is bit for bit the same with or without the dense copy.
#pragma once

#include "core/math.h"

#include <openvdb/openvdb.h>

namespace vdbp {

/// c[x][y][z] at fractions (u, v, w) ∈ [0, 1]³. Exact on a constant stencil; never outside the
/// range of the eight values (each lerp a + (b − a)·t stays within [a, b]).
inline double trilinear(const float (&c)[2][2][2], double u, double v, double w) {
    const auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
    const double c00 = lerp(c[0][0][0], c[0][0][1], w), c01 = lerp(c[0][1][0], c[0][1][1], w);
    const double c10 = lerp(c[1][0][0], c[1][0][1], w), c11 = lerp(c[1][1][0], c[1][1][1], w);
    return lerp(lerp(c00, c01, v), lerp(c10, c11, v), u);
}

/// @brief The eight voxel values a trilinear lookup reads, and where in the cell it reads them.
/// `uniform`: every value is c[0][0][0] (a tile or the background), so the lookup is that value.
struct Stencil {
    float c[2][2][2];
    double u = 0, v = 0, w = 0;
    bool uniform = false;
    double value() const { return uniform ? double(c[0][0][0]) : trilinear(c, u, v, w); }
};

/// The stencil of the tree at index-space position @p idx (voxels floor(idx) .. floor(idx) + 1).
void treeStencil(openvdb::FloatGrid::ConstAccessor &acc, const Vec3 &idx, Stencil &s);

/// Trilinear value of the tree at index-space position @p idx (the stencil floor(idx) ..
/// floor(idx) + 1). Where the stencil lies inside one 8³ leaf (7 of 8 positions on each axis,
/// (7/8)³ ≈ 67% of lookups), one leaf probe and eight reads from its buffer instead of eight
/// accessor probes; where no leaf holds it, the tile (or background) value of the whole block.
double sampleTree(openvdb::FloatGrid::ConstAccessor &acc, const Vec3 &idx);

}  // namespace vdbp
