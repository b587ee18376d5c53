#include "media/majorant_grid.h"

namespace vdbp {

MajorantGrid::MajorantGrid(const Box3 &bounds, double cellSize, int maxRes) : bounds_(bounds) {
    const Vec3 ext = bounds.extent();
    for (int a = 0; a < 3; ++a) {
        const double n = std::ceil(ext[a] / std::max(cellSize, 1e-300));
        res_[a] = int(std::clamp(n, 1.0, double(maxRes)));
        cellSize_[a] = ext[a] > 0 ? ext[a] / res_[a] : 1.0;
    }
    data_.assign(size_t(res_[0]) * res_[1] * res_[2], 0.0);
    min_.assign(data_.size(), 0.0);
}

void MajorantGrid::splatMax(const Box3 &box, double value) {
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
        lo[a] = int(std::floor((box.lo[a] - bounds_.lo[a]) / cellSize_[a]));
        hi[a] = int(std::floor((box.hi[a] - bounds_.lo[a]) / cellSize_[a]));
        lo[a] = std::clamp(lo[a], 0, res_[a] - 1);
        hi[a] = std::clamp(hi[a], 0, res_[a] - 1);
    }
    for (int z = lo[2]; z <= hi[2]; ++z)
        for (int y = lo[1]; y <= hi[1]; ++y)
            for (int x = lo[0]; x <= hi[0]; ++x) {
                double &c = data_[index(x, y, z)];
                c = std::max(c, value);
            }
}

void MajorantGrid::add(const MajorantGrid &o) {
    for (size_t i = 0; i < data_.size() && i < o.data_.size(); ++i) {
        data_[i] += o.data_[i];
        min_[i] += o.min_[i];
    }
}

Box3 MajorantGrid::cellBox(int x, int y, int z) const {
    Box3 b;
    const int c[3] = {x, y, z};
    for (int a = 0; a < 3; ++a) {
        b.lo[a] = bounds_.lo[a] + c[a] * cellSize_[a];
        b.hi[a] = bounds_.lo[a] + (c[a] + 1) * cellSize_[a];
    }
    return b;
}

void MajorantGrid::setMinorant(int x, int y, int z, double value) {
    const size_t i = index(x, y, z);
    min_[i] = std::clamp(std::isfinite(value) ? value : 0.0, 0.0, data_[i]);
}

double MajorantGrid::maxValue() const {
    double m = 0;
    for (double v : data_) m = std::max(m, v);
    return m;
}

MajorantGrid::Iterator::Iterator(const MajorantGrid &g, const Ray &ray, double tMin, double tMax) {
    double t0, t1;
    if (g.data_.empty() || !g.bounds_.intersect(ray, tMin, tMax, t0, t1)) return;
    g_ = &g;
    t_ = t0;
    tEnd_ = t1;
    done_ = false;
    const Vec3 p = ray.at(t0);
    for (int a = 0; a < 3; ++a) {
        const double rel = (p[a] - g.bounds_.lo[a]) / g.cellSize_[a];
        cell_[a] = std::clamp(int(std::floor(rel)), 0, g.res_[a] - 1);
        const double d = ray.dir[a];
        if (d > 0) {
            step_[a] = 1;
            tNext_[a] = t0 + ((cell_[a] + 1) * g.cellSize_[a] + g.bounds_.lo[a] - p[a]) / d;
            tDelta_[a] = g.cellSize_[a] / d;
        } else if (d < 0) {
            step_[a] = -1;
            tNext_[a] = t0 + (cell_[a] * g.cellSize_[a] + g.bounds_.lo[a] - p[a]) / d;
            tDelta_[a] = -g.cellSize_[a] / d;
        } else {
            step_[a] = 0;
            tNext_[a] = kInfinity;
            tDelta_[a] = kInfinity;
        }
    }
}

bool MajorantGrid::Iterator::next(double &t0, double &t1, double &majorant) {
    double minorant;
    return next(t0, t1, majorant, minorant);
}

bool MajorantGrid::Iterator::next(double &t0, double &t1, double &majorant, double &minorant) {
    if (done_) return false;
    // Leave the current cell along the axis whose boundary comes first.
    int a = 0;
    if (tNext_[1] < tNext_[a]) a = 1;
    if (tNext_[2] < tNext_[a]) a = 2;
    t0 = t_;
    t1 = std::max(t0, std::min(tNext_[a], tEnd_));
    const size_t i = g_->index(cell_[0], cell_[1], cell_[2]);
    majorant = g_->data_[i];
    minorant = g_->min_[i];
    t_ = t1;
    if (t1 >= tEnd_) {
        done_ = true;
    } else {
        cell_[a] += step_[a];
        tNext_[a] += tDelta_[a];
        if (cell_[a] < 0 || cell_[a] >= g_->res_[a]) done_ = true;
    }
    return true;
}

}  // namespace vdbp
