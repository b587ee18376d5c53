#include "photons/radiance_cache.h"

#include "photons/ball_kernel.h"

#include <algorithm>
#include <cmath>
#include <thread>

namespace vdbp {

namespace {
constexpr int kMaxOrder = RadianceCache::kMaxOrder, kMaxCoeffs = (kMaxOrder + 1) * (kMaxOrder + 1);
/// Gather radii sampled to size the lattice.
constexpr size_t kRadiusSamples = 256;
/// Bricks the lattice's box may span (the table costs 4 bytes each, filled or not).
constexpr size_t kMaxBrickTable = size_t(1) << 24;

enum : uint8_t { kEmpty = 0, kFilling = 1, kReady = 2 };

/// Real spherical harmonics Y_lm(d) up to `order`, in the order (l, m = −l..l); Σ_m Y_lm(a)Y_lm(b)
/// = (2l+1)/(4π) P_l(a·b).
void realSH(const Vec3 &d, int order, double *Y) {
    const double x = d.x(), y = d.y(), z = d.z();
    Y[0] = 0.28209479177387814;
    if (order < 1) return;
    Y[1] = 0.4886025119029199 * y;
    Y[2] = 0.4886025119029199 * z;
    Y[3] = 0.4886025119029199 * x;
    if (order < 2) return;
    Y[4] = 1.0925484305920792 * x * y;
    Y[5] = 1.0925484305920792 * y * z;
    Y[6] = 0.31539156525252005 * (3 * z * z - 1);
    Y[7] = 1.0925484305920792 * x * z;
    Y[8] = 0.5462742152960396 * (x * x - y * y);
    if (order < 3) return;
    Y[9] = 0.5900435899266435 * y * (3 * x * x - y * y);
    Y[10] = 2.890611442640554 * x * y * z;
    Y[11] = 0.4570457994644658 * y * (5 * z * z - 1);
    Y[12] = 0.3731763325901154 * z * (5 * z * z - 3);
    Y[13] = 0.4570457994644658 * x * (5 * z * z - 1);
    Y[14] = 1.445305721320277 * z * (x * x - y * y);
    Y[15] = 0.5900435899266435 * x * (x * x - 3 * y * y);
    if (order < 4) return;
    const double x2 = x * x, y2 = y * y, z2 = z * z;
    Y[16] = 2.5033429417967046 * x * y * (x2 - y2);
    Y[17] = 1.7701307697799304 * y * z * (3 * x2 - y2);
    Y[18] = 0.9461746957575601 * x * y * (7 * z2 - 1);
    Y[19] = 0.6690465435572892 * y * z * (7 * z2 - 3);
    Y[20] = 0.10578554691520431 * ((35 * z2 - 30) * z2 + 3);
    Y[21] = 0.6690465435572892 * x * z * (7 * z2 - 3);
    Y[22] = 0.47308734787878004 * (x2 - y2) * (7 * z2 - 1);
    Y[23] = 1.7701307697799304 * x * z * (x2 - 3 * y2);
    Y[24] = 0.6258357354491761 * (x2 * x2 - 6 * x2 * y2 + y2 * y2);
}

/// G_l of the phase mixture: Σ_j w_j g_j^l / Σ_j w_j (g^l for one lobe, 1 when isotropic).
void phaseBands(const PhaseMix &phase, int order, double *G) {
    const int lobes = phase.n ? phase.n : 1;
    const double total = phase.n > 1 ? phase.total() : 1.0;
    for (int l = 0; l <= order; ++l) G[l] = 0;
    for (int i = 0; i < lobes; ++i) {
        const double g = phase.n ? phase.g[i] : 0.0, w = phase.n > 1 ? phase.w[i] : 1.0;
        double gl = 1;
        for (int l = 0; l <= order; ++l, gl *= g) G[l] += w * gl;
    }
    for (int l = 0; l <= order; ++l) G[l] /= total;
}
}  // namespace

struct RadianceCache::Brick {
    explicit Brick(int stride)
        : state(new std::atomic<uint8_t>[kBrickPoints]), data(new float[size_t(stride) * kBrickPoints]) {
        for (int i = 0; i < kBrickPoints; ++i) state[i].store(kEmpty, std::memory_order_relaxed);
    }
    std::unique_ptr<std::atomic<uint8_t>[]> state;
    std::unique_ptr<float[]> data;
};

int RadianceCache::autoOrder(double maxAbsG) {
    const double g = std::abs(maxAbsG);
    double omitted = g;  // g^(L+1)
    for (int L = 0; L <= kMaxOrder; ++L, omitted *= g)
        if (omitted <= kMaxOmittedBand) return L;
    return -1;
}

RadianceCache::RadianceCache(const PhotonMap &map, const Media &media, const Params &params)
    : map_(map), media_(media), params_(params) {
    order_ = std::clamp(params.order, 0, kMaxOrder);
    coeffs_ = (order_ + 1) * (order_ + 1);
    if (media.empty() || params.k < 1 || map.size() <= size_t(params.k)) return;
    // The median gather radius over photons spread through the map.
    std::vector<double> radii;
    map.forSpreadPhotons(kRadiusSamples, params.k, params.maxRadius, [&](const Vec3 &, double r) {
        if (r > 0) radii.push_back(r);
    });
    if (radii.empty()) return;
    std::nth_element(radii.begin(), radii.begin() + radii.size() / 2, radii.end());
    double h = std::max(params.spacingRadii * radii[radii.size() / 2], 0.5 * media.finestVoxel());
    for (int tries = 0; tries < 12 && !usable_; ++tries, h *= 2) usable_ = layOut(h, params.memoryBudget);
}

RadianceCache::~RadianceCache() {
    for (int32_t i = 0; i < brickCount_; ++i) delete bricks_[i].load(std::memory_order_relaxed);
}

size_t RadianceCache::brickBytes() const {
    return sizeof(Brick) + kBrickPoints * (sizeof(std::atomic<uint8_t>) + sizeof(float) * size_t(stride()));
}

bool RadianceCache::layOut(double h, uint64_t budget) {
    const Box3 &b = media_.bounds();
    size_t table = 1;
    for (int a = 0; a < 3; ++a) {
        const double cells = std::ceil(b.extent()[a] / h);
        if (!(cells < 1e7)) return false;
        n_[a] = std::max(2, int(cells) + 1);
        nb_[a] = (n_[a] + kBrickSide - 1) / kBrickSide;
        table *= size_t(nb_[a]);
        if (table > kMaxBrickTable) return false;
    }
    h_ = h;
    lo_ = b.lo;
    slot_.assign(table, -1);
    // Bricks with a lattice point within one spacing of a non-empty majorant cell: every
    // trilinear stencil around a point where the medium scatters lies in them.
    const MajorantGrid &mg = media_.majorants();
    for (int z = 0; z < mg.res(2); ++z)
        for (int y = 0; y < mg.res(1); ++y)
            for (int x = 0; x < mg.res(0); ++x) {
                if (!(mg.cell(x, y, z) > 0)) continue;
                const Box3 cb = mg.cellBox(x, y, z);
                int bLo[3], bHi[3];
                for (int a = 0; a < 3; ++a) {
                    const int i0 = std::clamp(int(std::floor((cb.lo[a] - lo_[a]) / h)) - 1, 0, n_[a] - 1);
                    const int i1 = std::clamp(int(std::ceil((cb.hi[a] - lo_[a]) / h)) + 1, 0, n_[a] - 1);
                    bLo[a] = i0 / kBrickSide;
                    bHi[a] = i1 / kBrickSide;
                }
                for (int bz = bLo[2]; bz <= bHi[2]; ++bz)
                    for (int by = bLo[1]; by <= bHi[1]; ++by)
                        for (int bx = bLo[0]; bx <= bHi[0]; ++bx)
                            slot_[(size_t(bz) * nb_[1] + by) * nb_[0] + bx] = 0;
            }
    brickCount_ = 0;
    for (int32_t &s : slot_) s = s == 0 ? brickCount_++ : -1;
    const uint64_t worst = uint64_t(brickCount_) * brickBytes() + table * sizeof(int32_t);
    if (brickCount_ == 0 || (budget && worst > budget)) {
        slot_.clear();
        brickCount_ = 0;
        return false;
    }
    bricks_.reset(new std::atomic<Brick *>[size_t(brickCount_)]);
    for (int32_t i = 0; i < brickCount_; ++i) bricks_[i].store(nullptr, std::memory_order_relaxed);
    return true;
}

void RadianceCache::fill(const Vec3 &p, float *out, Media::Accessor &acc,
                         PhotonMap::Scratch &scratch) const {
    std::fill(out, out + stride(), 0.0f);
    ++acc.counts.photonQueries;
    const PhotonNeighbour *found = nullptr;
    const size_t n = map_.nearest(p, params_.k, scratch, found);
    if (n < 2) return;
    // As PhotonMap::estimate: the farthest photon sets the radius and is left out, unless the
    // cap is nearer (then every photon inside the cap counts).
    double r2 = double(found[0].dist2);
    const double max2 = params_.maxRadius > 0 ? params_.maxRadius * params_.maxRadius : kInfinity;
    const bool capped = r2 > max2;
    if (capped) r2 = max2;
    if (!(r2 > 0)) return;
    const double r = std::sqrt(r2);
    // Density-normalised: the photons weighted by the ball's local-linear kernel (as
    // PhotonMap::estimateNormalized), and the ball's mean σ_s for the lookup's density ratio.
    BallKernel kernel;
    if (params_.densityNormalized) kernel = BallKernel(media_, p, r, acc, /*localLinear=*/true);
    const Vec3 rel = p - map_.origin();
    double C[3][kMaxCoeffs] = {};
    double Y[kMaxCoeffs];
    size_t inside = 0;
    for (size_t i = capped ? 0 : 1; i < n; ++i) {
        if (capped && !(double(found[i].dist2) < r2)) continue;
        ++inside;
        const Photon &ph = map_.photons()[found[i].index];
        realSH(ph.direction(), order_, Y);
        const RGB f = ph.flux() * kernel.weight(ph.position() - rel);
        for (int c = 0; c < 3; ++c)
            for (int j = 0; j < coeffs_; ++j) C[c][j] += f[c] * Y[j];
    }
    if (inside == 0) return;
    const double inv = 1.0 / ((4.0 / 3.0) * kPi * r2 * r);
    for (int c = 0; c < 3; ++c)
        for (int j = 0; j < coeffs_; ++j) out[c * coeffs_ + j] = float(C[c][j] * inv);
    if (params_.densityNormalized) out[3 * coeffs_] = float(kernel.meanSigmaS());
    out[3 * coeffs_ + 1] = float(r);
}

const float *RadianceCache::point(int i, int j, int k, Media::Accessor &acc,
                                  PhotonMap::Scratch &scratch) const {
    const size_t b = (size_t(k / kBrickSide) * nb_[1] + j / kBrickSide) * nb_[0] + i / kBrickSide;
    const int32_t s = slot_[b];
    if (s < 0) return nullptr;
    Brick *brick = bricks_[s].load(std::memory_order_acquire);
    if (!brick) {
        auto *fresh = new Brick(stride());
        if (bricks_[s].compare_exchange_strong(brick, fresh, std::memory_order_acq_rel)) brick = fresh;
        else delete fresh;  // another thread's brick won; `brick` now holds it
    }
    const int local = ((k % kBrickSide) * kBrickSide + j % kBrickSide) * kBrickSide + i % kBrickSide;
    float *v = brick->data.get() + size_t(local) * stride();
    std::atomic<uint8_t> &state = brick->state[local];
    uint8_t st = state.load(std::memory_order_acquire);
    if (st == kReady) return v;
    if (st == kEmpty && state.compare_exchange_strong(st, kFilling, std::memory_order_acq_rel)) {
        fill(lo_ + Vec3(i, j, k) * h_, v, acc, scratch);
        state.store(kReady, std::memory_order_release);
        filled_.fetch_add(1, std::memory_order_relaxed);
        return v;
    }
    // Another thread is filling it (a few microseconds).
    while (state.load(std::memory_order_acquire) != kReady) std::this_thread::yield();
    return v;
}

bool RadianceCache::lookup(const Vec3 &x, const Vec3 &dOut, const PhaseMix &phase, const RGB &sigmaS,
                           Media::Accessor &acc, PhotonMap::Scratch &scratch, RGB &E,
                           double &radius) const {
    if (!usable_) return false;
    int i0[3];
    double f[3];
    for (int a = 0; a < 3; ++a) {
        const double u = (x[a] - lo_[a]) / h_;
        if (!(u >= 0) || !(u <= double(n_[a] - 1))) return false;
        i0[a] = std::min(int(u), n_[a] - 2);
        f[a] = u - i0[a];
    }
    const int s = stride();
    float acc8[3 * kMaxCoeffs + 2] = {};
    for (int corner = 0; corner < 8; ++corner) {
        const int di = corner & 1, dj = (corner >> 1) & 1, dk = (corner >> 2) & 1;
        const double w = (di ? f[0] : 1 - f[0]) * (dj ? f[1] : 1 - f[1]) * (dk ? f[2] : 1 - f[2]);
        if (!(w > 0)) continue;  // a point on the lattice's face needs no values past it
        const float *v = point(i0[0] + di, i0[1] + dj, i0[2] + dk, acc, scratch);
        if (!v) return false;
        for (int q = 0; q < s; ++q) acc8[q] += float(w) * v[q];
    }
    double Y[kMaxCoeffs], G[kMaxOrder + 1];
    realSH(dOut, order_, Y);
    phaseBands(phase, order_, G);
    for (int c = 0; c < 3; ++c) {
        double e = 0;
        for (int l = 0, j = 0; l <= order_; ++l) {
            double band = 0;
            for (int m = -l; m <= l; ++m, ++j) band += Y[j] * acc8[c * coeffs_ + j];
            e += G[l] * band;
        }
        E[c] = std::max(e, 0.0);  // a band-limited phase function can dip below zero
    }
    radius = acc8[3 * coeffs_ + 1];
    const double mean = acc8[3 * coeffs_];
    if (params_.densityNormalized && mean > 0)
        E *= std::min(sigmaS.average() / mean, BallKernel::kMaxDensityRatio);
    return true;
}

}  // namespace vdbp
