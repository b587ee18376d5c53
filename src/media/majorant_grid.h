// vdb_photon — a coarse world-space grid of extinction majorants.
//
// Each cell holds an upper bound of max-channel σ_t over the cell (summed over the volumes that
// overlap it) and a lower bound of min-channel σ_t there, the minorant. Delta and ratio tracking
// walk it cell by cell (3D DDA), so empty cells are skipped at no cost and thin cells make few
// null collisions; residual ratio tracking integrates the minorant in closed form and tracks only
// the rest (free_flight.h), so a homogeneous cell costs no collisions and adds no noise.
#pragma once

#include "core/math.h"

#include <vector>

namespace vdbp {

class MajorantGrid {
public:
    MajorantGrid() = default;
    /// A grid over `bounds` with cells about `cellSize` wide (at most maxRes per axis).
    MajorantGrid(const Box3 &bounds, double cellSize, int maxRes = 128);

    /// Raise every cell overlapping `box` to at least `value` (use a fresh grid per volume).
    void splatMax(const Box3 &box, double value);
    /// Add another grid of the same layout cell by cell (majorants and minorants).
    void add(const MajorantGrid &o);
    /// The world box of cell (x, y, z).
    Box3 cellBox(int x, int y, int z) const;
    /// Set the minorant of cell (x, y, z); it is clamped to [0, majorant].
    void setMinorant(int x, int y, int z, double value);
    double minorant(int x, int y, int z) const { return min_[index(x, y, z)]; }

    const Box3 &bounds() const { return bounds_; }
    int res(int axis) const { return res_[axis]; }
    double cell(int x, int y, int z) const { return data_[index(x, y, z)]; }
    double maxValue() const;
    size_t cellCount() const { return data_.size(); }

    /// @brief Walks the cells a ray crosses in [tMin, tMax]: next() gives (t0, t1, majorant).
    class Iterator {
    public:
        Iterator(const MajorantGrid &g, const Ray &ray, double tMin, double tMax);
        bool next(double &t0, double &t1, double &majorant);
        /// The same, with the cell's minorant.
        bool next(double &t0, double &t1, double &majorant, double &minorant);

    private:
        const MajorantGrid *g_ = nullptr;
        double t_ = 0, tEnd_ = 0;
        int cell_[3] = {0, 0, 0}, step_[3] = {0, 0, 0};
        double tNext_[3] = {0, 0, 0}, tDelta_[3] = {0, 0, 0};
        bool done_ = true;
    };

private:
    size_t index(int x, int y, int z) const { return (size_t(z) * res_[1] + y) * res_[0] + x; }
    Box3 bounds_;
    int res_[3] = {0, 0, 0};
    Vec3 cellSize_{1, 1, 1};
    std::vector<double> data_;
    std::vector<double> min_;  ///< minorants, 0 unless set
};

}  // namespace vdbp
