#include "media/shadow_cache.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <new>
#include <utility>

namespace vdbp {

namespace {
/// The lattice of a table: axes (u, v, w = the direction the light travels), the media's box in
/// that frame, and the node counts at a spacing.
struct Layout {
    Vec3 axis[3];
    double lo[3], hi[3];
    int n[3];

    Layout(const Media &media, const Vec3 &travel) {
        axis[2] = travel / travel.length();
        coordinateSystem(axis[2], axis[0], axis[1]);
        const Box3 &b = media.bounds();
        for (int a = 0; a < 3; ++a) lo[a] = kInfinity, hi[a] = -kInfinity;
        for (int corner = 0; corner < 8; ++corner) {
            const Vec3 p((corner & 1) ? b.hi.x() : b.lo.x(), (corner & 2) ? b.hi.y() : b.lo.y(),
                         (corner & 4) ? b.hi.z() : b.lo.z());
            for (int a = 0; a < 3; ++a) {
                lo[a] = std::min(lo[a], p.dot(axis[a]));
                hi[a] = std::max(hi[a], p.dot(axis[a]));
            }
        }
    }
    /// Node counts at spacing h, and the table's bytes (in double: no overflow for absurd
    /// sizes). Across the light one node of margin each side, where τ = 0: the interpolation's
    /// fall-off at the shadow's edge stays outside the media's own shadow. Along it, the first
    /// node on the side facing the light (τ = 0) and the last past the far side.
    double size(double h) {
        for (int a = 0; a < 2; ++a) n[a] = int(std::min(1e9, std::ceil((hi[a] - lo[a]) / h))) + 3;
        n[2] = std::max(2, int(std::min(1e9, std::ceil((hi[2] - lo[2]) / h))) + 1);
        return double(n[0]) * double(n[1]) * double(n[2]) * 3.0 * sizeof(float);
    }
};

bool usable(const Media &media, const Vec3 &travel, double spacing) {
    const double len = travel.length();
    return !media.empty() && spacing > 0 && std::isfinite(spacing) && len > 0 && std::isfinite(len);
}
}  // namespace

double ShadowCache::bytesAt(const Media &media, const Vec3 &travelDir, double spacing) {
    if (!usable(media, travelDir, spacing)) return 0;
    return Layout(media, travelDir).size(spacing);
}

std::unique_ptr<ShadowCache> ShadowCache::build(const Media &media, const Vec3 &travelDir, double spacing,
                                                uint64_t budgetBytes, double maxSpacing) {
    const auto start = std::chrono::steady_clock::now();
    if (!usable(media, travelDir, spacing)) return nullptr;
    std::unique_ptr<ShadowCache> c(new ShadowCache);
    c->media_ = &media;
    Layout layout(media, travelDir);
    Vec3 *ax = c->axis_;
    for (int a = 0; a < 3; ++a) ax[a] = layout.axis[a];
    double h = spacing;
    for (int tries = 0; layout.size(h) > double(budgetBytes); ++tries) {
        if (tries == 64) return nullptr;  // a budget too small for any table
        h *= 1.02 * std::cbrt(layout.size(h) / std::max(1.0, double(budgetBytes)));
    }
    if (h > maxSpacing) return nullptr;
    const int *n = layout.n;
    for (int a = 0; a < 3; ++a) c->n_[a] = n[a];
    const double *lo = layout.lo;
    c->h_ = h;
    c->invH_ = 1.0 / h;
    c->origin_ = ax[0] * (lo[0] - h) + ax[1] * (lo[1] - h) + ax[2] * lo[2];
    try {
        c->tau_.reset(new float[size_t(n[0]) * n[1] * n[2] * 3]);
    } catch (const std::bad_alloc &) {
        return nullptr;
    }

    // Each column from the side facing the light: τ at node k + 1 is τ at node k plus Simpson's
    // rule over the interval between them, σ_t looked up only where a majorant cell is not empty.
    std::atomic<uint64_t> lookups{0};
    const int n0 = n[0], n2 = n[2];
    const size_t plane = c->node(0, 0, 1);  // floats from one plane to the next
    tbb::parallel_for(tbb::blocked_range<int>(0, n[1]), [&](const tbb::blocked_range<int> &rows) {
        Media::Accessor acc = media.accessor();
        std::vector<std::pair<double, double>> cells;
        uint64_t count = 0;
        for (int j = rows.begin(); j != rows.end(); ++j)
            for (int i = 0; i < n0; ++i) {
                const Ray ray{c->origin_ + ax[0] * (i * h) + ax[1] * (j * h), ax[2]};
                const double tEnd = (n2 - 1) * h;
                cells.clear();
                MajorantGrid::Iterator it(media.majorants(), ray, 0.0, tEnd);
                double t0, t1, maj;
                while (it.next(t0, t1, maj)) {
                    if (!(maj > 0)) continue;
                    if (!cells.empty() && t0 <= cells.back().second)
                        cells.back().second = std::max(cells.back().second, t1);
                    else
                        cells.emplace_back(t0, t1);
                }
                float *col = &c->tau_[c->node(i, j, 0)];
                for (int ch = 0; ch < 3; ++ch) col[ch] = 0.0f;  // τ = 0 at the side facing the light
                if (cells.empty()) {  // no media in this column: τ = 0 all along
                    for (int k = 1; k < n2; ++k)
                        for (int ch = 0; ch < 3; ++ch) col[k * plane + ch] = 0.0f;
                    continue;
                }
                RGB tau(0.0), fa(0.0);
                bool haveA = false;
                size_t cell = 0;
                for (int k = 0; k + 1 < n2; ++k) {
                    const double a = k * h, bEnd = a + h;
                    while (cell < cells.size() && cells[cell].second <= a) ++cell;
                    if (cell < cells.size() && cells[cell].first < bEnd) {
                        if (!haveA) fa = media.sigmaT(ray.at(a), acc);
                        const RGB fm = media.sigmaT(ray.at(a + 0.5 * h), acc);
                        const RGB fb = media.sigmaT(ray.at(bEnd), acc);
                        count += haveA ? 2 : 3;
                        tau += (fa + 4.0 * fm + fb) * (h / 6.0);
                        fa = fb;
                        haveA = true;
                    } else {
                        haveA = false;  // an empty interval: τ carries over
                    }
                    for (int ch = 0; ch < 3; ++ch) col[(k + 1) * plane + ch] = float(tau[ch]);
                }
            }
        lookups.fetch_add(count, std::memory_order_relaxed);
    });
    c->lookups_ = lookups.load();
    c->seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return c;
}

namespace {
/// Catmull–Rom weights at t in [0, 1] for the nodes −1, 0, 1, 2.
void catmullRom(double t, double w[4]) {
    const double t2 = t * t, t3 = t2 * t;
    w[0] = 0.5 * (-t3 + 2.0 * t2 - t);
    w[1] = 0.5 * (3.0 * t3 - 5.0 * t2 + 2.0);
    w[2] = 0.5 * (-3.0 * t3 + 4.0 * t2 + t);
    w[3] = 0.5 * (t3 - t2);
}
}  // namespace

RGB ShadowCache::acrossColumns(int k, int i, int j, double fx, double fy) const {
    // Bicubic (Catmull–Rom) over the 4×4 columns around p, limited to the range of the 2×2 that
    // enclose it: no overshoot past a shadow's edge and never a negative τ. Bilinear
    // interpolation overestimated τ where it is convex across the columns (the lit side of a
    // puff), by a bias that falls as the spacing squared (see the file comment).
    double wx[4], wy[4];
    catmullRom(fx, wx);
    catmullRom(fy, wy);
    int ix[4], iy[4];
    for (int a = 0; a < 4; ++a) {
        ix[a] = std::clamp(i - 1 + a, 0, n_[0] - 1);
        iy[a] = std::clamp(j - 1 + a, 0, n_[1] - 1);
    }
    double sum[3] = {0, 0, 0}, lo[3], hi[3];
    for (int ch = 0; ch < 3; ++ch) lo[ch] = kInfinity, hi[ch] = -kInfinity;
    for (int b = 0; b < 4; ++b) {
        const float *row = &tau_[node(0, iy[b], k)];
        double r[3] = {0, 0, 0};
        for (int a = 0; a < 4; ++a) {
            const float *v = row + size_t(ix[a]) * 3;
            for (int ch = 0; ch < 3; ++ch) {
                r[ch] += wx[a] * double(v[ch]);
                if ((a == 1 || a == 2) && (b == 1 || b == 2)) {
                    lo[ch] = std::min(lo[ch], double(v[ch]));
                    hi[ch] = std::max(hi[ch], double(v[ch]));
                }
            }
        }
        for (int ch = 0; ch < 3; ++ch) sum[ch] += wy[b] * r[ch];
    }
    RGB out;
    for (int ch = 0; ch < 3; ++ch) out[ch] = std::clamp(sum[ch], lo[ch], hi[ch]);
    return out;
}

RGB ShadowCache::opticalDepth(const Vec3 &p, Media::Accessor &acc) const {
    const Vec3 d = p - origin_;
    const double x = d.dot(axis_[0]) * invH_, y = d.dot(axis_[1]) * invH_;
    // Outside the table across the light (and NaN): no media between p and the light.
    if (!(x >= 0 && x < double(n_[0] - 1) && y >= 0 && y < double(n_[1] - 1))) return RGB(0.0);
    const double z = d.dot(axis_[2]) * invH_;
    if (!(z > 0)) return RGB(0.0);  // on the light's side of the media
    // τ at the lattice plane k just on the light's side of p, interpolated across the columns; then
    // the segment from that plane to p (at most one spacing) integrated at p itself. Linear
    // interpolation along the column would overestimate τ just inside a lit surface (τ is 0,
    // then rises: convex), by up to σ_t·spacing/4, and darken it where σ_t·spacing is large.
    const bool past = !(z < double(n_[2] - 1));  // past the last plane: the media have ended
    const int k = past ? n_[2] - 1 : int(z);
    const int i = int(x), j = int(y);
    RGB out = acrossColumns(k, i, j, x - i, y - j);
    const double s = past ? 0.0 : (z - k) * h_;
    if (s > 0) {
        // Two-point Gauss–Legendre over [plane, p]: exact for a cubic σ_t (the trilinear density
        // along a ray inside one voxel; the stretch may cross a voxel face, then nearly so).
        constexpr double kG = 0.21132486540518713;  // (1 − 1/√3) / 2
        const Vec3 &w = axis_[2];
        out += (media_->sigmaT(p - w * (s * kG), acc) + media_->sigmaT(p - w * (s * (1.0 - kG)), acc)) * (0.5 * s);
    }
    return out;
}

}  // namespace vdbp
