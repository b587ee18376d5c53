// vdb_photon — comparing one frame (see frame_compare.h).
#include "compare/frame_compare.h"

#include <algorithm>
#include <cstdio>
#include <utility>

#include "compare/grid_diff.h"
#include "compare/grid_stats.h"
#include "core/error.h"
#include "io/vdb_reader.h"

namespace vdbp {

namespace {

bool hasGrid(const std::vector<GridHeader> &headers, const std::string &name) {
    return std::any_of(headers.begin(), headers.end(),
                       [&](const GridHeader &h) { return h.name == name; });
}

std::string gridList(const std::vector<GridHeader> &headers) {
    std::string s;
    for (const GridHeader &h : headers)
        s += (s.empty() ? "" : ", ") + (h.name.empty() ? "''" : h.name);
    return s.empty() ? "no grids" : s;
}

std::string vecText(const Vec3d3 &v) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "(%g, %g, %g)", v[0], v[1], v[2]);
    return buf;
}

/// The notes on how A's and B's grids differ in kind (what the numbers alone do not say).
void noteMismatches(GridComparison &g) {
    const GridStats &a = g.a, &b = g.b;
    if (a.type != b.type) g.notes.push_back("type differs: A " + a.type + ", B " + b.type);
    if (a.gridClass != b.gridClass)
        g.notes.push_back("class differs: A " + a.gridClass + ", B " + b.gridClass);
    if (a.voxelSize != b.voxelSize)
        g.notes.push_back("voxel size differs: A " + vecText(a.voxelSize) + ", B " +
                          vecText(b.voxelSize));
    else if (!g.transformsMatch)
        g.notes.push_back("transform differs (same voxel size: offset or rotation)");
    if (a.savedAsHalf != b.savedAsHalf)
        g.notes.push_back(std::string("stored as half floats in ") + (a.savedAsHalf ? "A" : "B") +
                          " only");
}

}  // namespace

FrameComparison compareFrame(const std::string &fileA, const std::string &fileB,
                             const std::vector<std::string> &grids, std::optional<int> frame) {
    FrameComparison fc;
    fc.frame = frame;
    fc.fileA = fileA, fc.fileB = fileB;

    // Step 1: the grids asked for (all of both files when none), read as stored.
    const StoredGrids inA = readGridsAsStored(fileA, grids), inB = readGridsAsStored(fileB, grids);
    std::vector<std::string> names = inA.names;
    for (const std::string &n : inB.names)
        if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
    for (const std::string &n : names)
        if (!hasGrid(inA.headers, n) && !hasGrid(inB.headers, n))
            throw inputError(fileA, "no grid named '" + n + "' in A (" + gridList(inA.headers) +
                                        ") nor in B " + fileB + " (" + gridList(inB.headers) +
                                        "); check --grids");

    // Step 2: each grid, measured and compared.
    const auto find = [](const StoredGrids &s, const std::string &n) {
        const auto it = std::find(s.names.begin(), s.names.end(), n);
        return it == s.names.end() ? openvdb::GridBase::Ptr()
                                   : s.grids[size_t(it - s.names.begin())];
    };
    for (const std::string &n : names) {
        GridComparison g;
        g.name = n;
        const openvdb::GridBase::Ptr a = find(inA, n), b = find(inB, n);
        if (a) g.a = computeGridStats(*a);
        if (b) g.b = computeGridStats(*b);
        for (const auto &[side, s] : {std::pair{"A", &g.a}, std::pair{"B", &g.b}})
            if (s->nonFinite > 0)
                g.notes.push_back(std::string(side) + " has " + std::to_string(s->nonFinite) +
                                  " NaN or infinite values, left out of its statistics");
        if (!a || !b) {
            g.notes.push_back(std::string("missing in ") + (a ? "B" : "A"));
        } else {
            g.transformsMatch = a->transform() == b->transform();
            noteMismatches(g);
            g.diff = diffGrids(a, b, g.notes);
        }
        fc.grids.push_back(std::move(g));
    }
    return fc;
}

}  // namespace vdbp
