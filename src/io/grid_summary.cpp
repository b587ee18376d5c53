// vdb_photon — a grid's summary for `vdb_photon info` and the quick look (see grid_summary.h).
#include "io/grid_summary.h"

#include "core/memory.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <type_traits>
#include <vector>

namespace vdbp {
namespace {

std::string formatNumber(double v) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.6g", v);
    return buf;
}

/// Fills the value range and background text of a GridInfo; used through GridBase::apply.
struct ValueSummary {
    GridInfo &info;

    template <class T> static double magnitude(const T &v) {
        if constexpr (std::is_arithmetic_v<T>) {
            return double(v);
        } else {
            double s = 0;
            for (int i = 0; i < openvdb::VecTraits<T>::Size; ++i) s += double(v[i]) * double(v[i]);
            return std::sqrt(s);
        }
    }
    template <class T> static std::string text(const T &v) {
        if constexpr (std::is_same_v<T, bool>) {
            return v ? "true" : "false";
        } else if constexpr (std::is_arithmetic_v<T>) {
            return formatNumber(double(v));
        } else {
            std::string s = "(";
            for (int i = 0; i < openvdb::VecTraits<T>::Size; ++i)
                s += (i ? ", " : "") + formatNumber(double(v[i]));
            return s + ")";
        }
    }

    template <class GridT> void operator()(const GridT &grid) const {
        using V = typename GridT::ValueType;
        constexpr bool kScalar = std::is_arithmetic_v<V>;
        constexpr bool kVector = openvdb::VecTraits<V>::IsVec;
        if constexpr (kScalar || kVector) {
            info.background = text(grid.background());
            double lo = std::numeric_limits<double>::infinity(), hi = -lo;
            for (auto it = grid.cbeginValueOn(); it; ++it) {
                const double m = magnitude(*it);
                lo = std::min(lo, m);
                hi = std::max(hi, m);
            }
            if (lo <= hi) {
                if constexpr (std::is_same_v<V, bool>) {
                    info.valueMin = lo > 0 ? "true" : "false";
                    info.valueMax = hi > 0 ? "true" : "false";
                } else {
                    info.valueMin = formatNumber(lo);
                    info.valueMax = formatNumber(hi);
                }
            }
        }
    }
};

std::string formatVec(const openvdb::Vec3d &v) {
    if (v.x() == v.y() && v.y() == v.z()) return formatNumber(v.x());
    return "(" + formatNumber(v.x()) + ", " + formatNumber(v.y()) + ", " + formatNumber(v.z()) +
           ")";
}

}  // namespace

GridInfo summariseGrid(const openvdb::GridBase &grid) {
    GridInfo info;
    info.name = grid.getName();
    info.type = grid.valueType();
    info.gridClass = openvdb::GridBase::gridClassToString(grid.getGridClass());
    info.voxelSize = grid.voxelSize();
    info.activeVoxels = grid.activeVoxelCount();
    info.memoryBytes = grid.memUsage();
    info.savedAsHalf = grid.saveFloatAsHalf();
    info.valueMin = info.valueMax = info.background = "-";
    info.worldMin = info.worldMax = openvdb::Vec3d(0.0);
    info.activeIndexBBox = grid.evalActiveVoxelBoundingBox();
    if (!info.activeIndexBBox.empty()) {
        const openvdb::BBoxd cells(info.activeIndexBBox.min().asVec3d() - 0.5,
                                   info.activeIndexBBox.max().asVec3d() + 0.5);
        const openvdb::BBoxd world = grid.transform().indexToWorld(cells);
        info.worldMin = world.min();
        info.worldMax = world.max();
    }
    grid.apply<openvdb::GridTypes>(ValueSummary{info});
    return info;
}

void printVdbInfo(const std::string &file, std::ostream &out) {
    const std::vector<GridInfo> infos = readGridInfo(file);
    out << file << ": " << infos.size() << (infos.size() == 1 ? " grid\n" : " grids\n");
    if (infos.empty()) return;

    // Build the cells, then pad each column to its widest entry.
    std::vector<std::vector<std::string>> rows = {{"name", "type", "class", "voxel size",
                                                   "active voxels", "memory", "value range",
                                                   "index bbox", "world bbox"}};
    for (const GridInfo &g : infos) {
        const auto &b = g.activeIndexBBox;
        const bool empty = g.empty();
        const bool isVector = g.type.compare(0, 3, "vec") == 0;
        rows.push_back({
            g.name.empty() ? "''" : g.name,
            g.type + (g.savedAsHalf ? " (half)" : ""),
            g.gridClass,
            formatVec(g.voxelSize),
            std::to_string(g.activeVoxels),
            formatBytes(g.memoryBytes),
            empty ? "-" : (isVector ? "|v| " : "") + g.valueMin + " .. " + g.valueMax,
            empty ? "empty"
                  : "[" + std::to_string(b.min().x()) + "," + std::to_string(b.min().y()) + "," +
                        std::to_string(b.min().z()) + "] .. [" + std::to_string(b.max().x()) +
                        "," + std::to_string(b.max().y()) + "," + std::to_string(b.max().z()) + "]",
            empty ? "empty" : "(" + formatNumber(g.worldMin.x()) + ", " +
                                  formatNumber(g.worldMin.y()) + ", " +
                                  formatNumber(g.worldMin.z()) + ") .. (" +
                                  formatNumber(g.worldMax.x()) + ", " +
                                  formatNumber(g.worldMax.y()) + ", " +
                                  formatNumber(g.worldMax.z()) + ")",
        });
    }
    std::vector<size_t> width(rows[0].size(), 0);
    for (const auto &row : rows)
        for (size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
    for (const auto &row : rows) {
        std::string line;
        for (size_t c = 0; c < row.size(); ++c) {
            line += row[c];
            if (c + 1 < row.size()) line += std::string(width[c] - row[c].size() + 2, ' ');
        }
        out << "  " << line << '\n';
    }
}

}  // namespace vdbp
