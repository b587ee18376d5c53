#include "photons/photon_map.h"

#include "core/error.h"
#include "photons/ball_kernel.h"
#include "photons/morton_order.h"
#include "photons/photon_knn.h"

#include <malloc.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace vdbp {

namespace {

/// Photons a forest's tree holds at most: max(kMinTreePhotons, ⌈n / kForestTrees⌉) for a map of
/// n (up to kMinTreePhotons photons a map is one tree, as it always was). Chosen so that the trees'
/// builds spread over the threads (FLANN builds one tree on one thread: ~0.1 s for 680k photons,
/// the largest serial step of a photon render at two threads) while a query rarely needs more
/// than one tree: a tree is a Morton cell tens of gather radii across.
constexpr size_t kMinTreePhotons = size_t(1) << 16;
constexpr size_t kForestTrees = 16;

struct Box {
    float lo[3], hi[3];
};

/// Squared distance from q to the box (0 inside), summed as PhotonDistance sums a photon's: per
/// axis the gap is no larger than to any photon in the box, each rounding is monotone, so a
/// photon's distance is never below its box's (pruning by it loses no photon).
float boxDistance2(const Box &b, const PackedFloat q[3]) {
    float d[3];
    for (int c = 0; c < 3; ++c) {
        const float x = q[c];
        d[c] = x < b.lo[c] ? x - b.lo[c] : x > b.hi[c] ? x - b.hi[c] : 0.0f;
    }
    return d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
}

}  // namespace

struct PhotonMap::Scratch::Impl {
    explicit Impl(int k_) : k(k_), result(k_) {}
    int k;
    NearestPhotons result;
};

/// A forest of FLANN kd-trees, each over one Morton cell's photons (a contiguous run of the
/// sorted photons), under a binary tree of the cells' bounding boxes. A query searches the trees
/// nearest first into one result and skips a box farther than the k-th photon found so far, so
/// it finds what one tree over all photons finds (the same k nearest; among equally far photons
/// the one found first counts as nearer, and the order of search differs). The cells depend on
/// the photons only, never on the thread count; the trees are built in parallel.
struct PhotonMap::Index {
    struct Tree {
        uint32_t begin = 0;  ///< first photon (the tree reports photon begin + i as i)
        size_t count = 0;
        std::unique_ptr<PhotonKdTree> tree;
    };
    struct Node {
        Box box{};
        int child[2] = {-1, -1};  ///< both -1: a leaf, holding `tree`
        int tree = -1;
    };
    std::vector<Tree> trees;
    std::vector<Node> nodes;  ///< nodes[0] the root; children after their parent

    /// Splits photons [b, e) (their codes sharing the bits above `bit`) into cells of at most
    /// maxTree photons: at the first bit, from `bit` down, on which they differ.
    int split(const std::vector<uint64_t> &code, size_t b, size_t e, int bit, size_t maxTree) {
        const int id = int(nodes.size());
        nodes.emplace_back();
        for (; e - b > maxTree && bit >= 0; --bit) {
            const uint64_t m = uint64_t(1) << bit;
            const size_t mid = size_t(std::partition_point(code.begin() + ptrdiff_t(b), code.begin() + ptrdiff_t(e),
                                                           [m](uint64_t c) { return !(c & m); }) -
                                      code.begin());
            if (mid == b || mid == e) continue;  // all on one side of this bit
            const int c0 = split(code, b, mid, bit - 1, maxTree), c1 = split(code, mid, e, bit - 1, maxTree);
            nodes[size_t(id)].child[0] = c0;
            nodes[size_t(id)].child[1] = c1;
            return id;
        }
        nodes[size_t(id)].tree = int(trees.size());
        trees.push_back(Tree{uint32_t(b), e - b, nullptr});
        return id;
    }

    /// The k nearest photons to `rel` (relative to the origin) into s.result, finished: entry 0
    /// the farthest.
    size_t query(const Vec3 &rel, Scratch::Impl &s) const {
        s.result.clear();
        const PackedFloat q[3] = {float(rel.x()), float(rel.y()), float(rel.z())};
        search(0, q, s.result);
        s.result.finish();
        return s.result.size();
    }

    /// Searches the node's trees, nearest box first, into `result`.
    void search(int node, const PackedFloat q[3], NearestPhotons &result) const {
        const Node &n = nodes[size_t(node)];
        if (n.tree >= 0) {
            const Tree &t = trees[size_t(n.tree)];
            result.setBase(t.begin);
            t.tree->findNeighbors(result, q, flann::SearchParams(flann::FLANN_CHECKS_UNLIMITED, 0.0f));
            return;
        }
        const float d0 = boxDistance2(nodes[size_t(n.child[0])].box, q),
                    d1 = boxDistance2(nodes[size_t(n.child[1])].box, q);
        const int first = d1 < d0 ? 1 : 0;
        const float dFirst = first ? d1 : d0, dSecond = first ? d0 : d1;
        if (dFirst <= result.worstDist()) search(n.child[first], q, result);
        if (dSecond <= result.worstDist()) search(n.child[1 - first], q, result);
    }
};

PhotonMap::Scratch::Scratch(int k) : impl(std::make_shared<Impl>(std::max(k, 1))) {}

PhotonMap::PhotonMap() = default;
PhotonMap::~PhotonMap() = default;
PhotonMap::PhotonMap(PhotonMap &&) noexcept = default;
PhotonMap &PhotonMap::operator=(PhotonMap &&) noexcept = default;

PhotonMap::PhotonMap(std::vector<Photon> photons, const Vec3 &origin, int leafSize, size_t maxTreePhotons)
    : photons_(std::move(photons)), origin_(origin) {
    if (photons_.empty()) return;
    if (photons_.size() >= size_t(0x7fffffff))
        throw Error(kExitOutOfMemory, "photon map: " + std::to_string(photons_.size()) +
                                          " photons stored, more than the kd-tree indexes (2^31 - 1)");
    std::vector<uint64_t> code;
    sortAlongMortonCurve(photons_, &code);
    index_ = std::make_unique<Index>();
    Index &ix = *index_;
    const size_t n = photons_.size();
    if (maxTreePhotons == 0) maxTreePhotons = std::max(kMinTreePhotons, (n + kForestTrees - 1) / kForestTrees);
    ix.split(code, 0, n, 62, maxTreePhotons);
    std::vector<uint64_t>().swap(code);
    // FLANN's exact single kd-trees, each indexing its photons' positions in place (a row stride
    // of sizeof(Photon); reorder=false, so it keeps no copy of the points): with the photons in
    // Morton order a leaf's photons are neighbours in memory anyway. Memory per stored photon:
    // 18 (the photon) + 8 (FLANN's row pointer) + 4 (its index permutation) + the nodes.
    const flann::KDTreeSingleIndexParams params(/*leaf_max_size=*/std::max(1, leafSize), /*reorder=*/false);
    // The trees (and their row pointers) are made on this thread, where the sort's freed
    // buffers are (glibc gives each thread its own arena: made on the builders' threads, the
    // map's peak grew by 11 bytes a photon); only the builds run in parallel. What the builds
    // allocate on other threads (their index permutations and nodes, ~5.5 bytes a photon)
    // cannot reuse this thread's free memory, so that is handed back to the system first.
    malloc_trim(0);
    for (Index::Tree &t : ix.trees)
        t.tree = std::make_unique<PhotonKdTree>(
            flann::Matrix<PackedFloat>(photons_[t.begin].pos, t.count, 3, sizeof(Photon)), params);
    tbb::parallel_for(size_t(0), ix.trees.size(), size_t(1), [&](size_t i) { ix.trees[i].tree->buildIndex(); });
    // The boxes, leaves first (children come after their parents).
    for (size_t i = ix.nodes.size(); i-- > 0;) {
        Index::Node &nd = ix.nodes[i];
        Box &b = nd.box;
        if (nd.tree >= 0) {
            const Index::Tree &t = ix.trees[size_t(nd.tree)];
            for (int c = 0; c < 3; ++c) b.lo[c] = b.hi[c] = photons_[t.begin].pos[c];
            for (size_t k = t.begin; k < t.begin + t.count; ++k)
                for (int c = 0; c < 3; ++c) {
                    const float v = photons_[k].pos[c];
                    b.lo[c] = std::min(b.lo[c], v);
                    b.hi[c] = std::max(b.hi[c], v);
                }
        } else {
            const Box &b0 = ix.nodes[size_t(nd.child[0])].box, &b1 = ix.nodes[size_t(nd.child[1])].box;
            for (int c = 0; c < 3; ++c) b.lo[c] = std::min(b0.lo[c], b1.lo[c]), b.hi[c] = std::max(b0.hi[c], b1.hi[c]);
        }
    }
}

size_t PhotonMap::treeCount() const { return index_ ? index_->trees.size() : 0; }

size_t PhotonMap::memoryBytes() const {
    if (!index_) return photons_.capacity() * sizeof(Photon);
    // FLANN's usedMemory counts its node pool and permutation, not its row pointers
    // (NNIndex::points_, resized to exactly one pointer a photon).
    size_t bytes = photons_.capacity() * sizeof(Photon) + photons_.size() * sizeof(PackedFloat *) +
                   index_->nodes.capacity() * sizeof(Index::Node) + index_->trees.capacity() * sizeof(Index::Tree);
    for (const Index::Tree &t : index_->trees) bytes += size_t(t.tree->usedMemory());
    return bytes;
}

namespace {

/// The ball of a finished query: its squared radius (the farthest photon's, or the cap when
/// that is nearer; then every photon inside the cap counts) and where the summed photons start.
/// False when there is no ball (fewer than two photons, or all at one point).
bool queryBall(const PhotonNeighbour *found, size_t n, double maxRadius, double &r2, bool &capped) {
    if (n < 2) return false;
    r2 = double(found[0].dist2);
    const double max2 = maxRadius > 0 ? maxRadius * maxRadius : kInfinity;
    capped = r2 > max2;
    if (capped) r2 = max2;
    return r2 > 0;
}

/// Σ ΔΦ_i p(ω_i → dOut) w(o_i) over the ball's photons (the farthest left out unless capped),
/// o_i the photon's offset from x; `inside` gets how many were summed.
template <class Weight>
RGB ballSum(const std::vector<Photon> &photons, const PhotonNeighbour *found, size_t n, double r2, bool capped,
            const Vec3 &dOut, const PhaseMix &phase, int phaseOrder, size_t &inside, Weight &&weight) {
    RGB sum(0.0);
    inside = 0;
    for (size_t i = capped ? 0 : 1; i < n; ++i) {
        if (capped && !(double(found[i].dist2) < r2)) continue;
        ++inside;
        const Photon &p = photons[found[i].index];
        const double f = phaseOrder < 0 ? phase.eval(p.direction(), dOut)
                                        : phase.evalBandLimited(p.direction(), dOut, phaseOrder);
        sum += p.flux() * (f * weight(p));
    }
    return sum;
}

double ballVolume(double r2) { return (4.0 / 3.0) * kPi * r2 * std::sqrt(r2); }

}  // namespace

RGB PhotonMap::estimate(const Vec3 &x, const Vec3 &dOut, const PhaseMix &phase, int k,
                        double maxRadius, Scratch &scratch, double *radius, int phaseOrder) const {
    if (radius) *radius = 0;
    const PhotonNeighbour *found = nullptr;
    const size_t n = nearest(x, k, scratch, found);
    double r2;
    bool capped;
    if (!queryBall(found, n, maxRadius, r2, capped)) return RGB(0.0);
    size_t inside;
    RGB sum = ballSum(photons_, found, n, r2, capped, dOut, phase, phaseOrder, inside,
                      [](const Photon &) { return 1.0; });
    if (inside == 0) return RGB(0.0);
    sum = max(sum, RGB(0.0));  // a band-limited phase function can dip below zero
    if (radius) *radius = std::sqrt(r2);
    return sum / ballVolume(r2);
}

RGB PhotonMap::estimateNormalized(const Vec3 &x, const Vec3 &dOut, const PhaseMix &phase, int k,
                                  double maxRadius, Scratch &scratch, const Media &media,
                                  Media::Accessor &acc, const RGB &sigmaS, bool localLinear,
                                  double *radius, int phaseOrder) const {
    if (radius) *radius = 0;
    const PhotonNeighbour *found = nullptr;
    const size_t n = nearest(x, k, scratch, found);
    double r2;
    bool capped;
    if (!queryBall(found, n, maxRadius, r2, capped)) return RGB(0.0);
    const double r = std::sqrt(r2);
    const BallKernel kernel(media, x, r, acc, localLinear);
    const Vec3 rel = x - origin_;  // photon positions are relative to the origin
    size_t inside;
    RGB sum = ballSum(photons_, found, n, r2, capped, dOut, phase, phaseOrder, inside,
                      [&](const Photon &p) { return kernel.weight(p.position() - rel); });
    if (inside == 0) return RGB(0.0);
    sum = max(sum, RGB(0.0));  // negative weights, or a band-limited phase function's dips
    if (radius) *radius = r;
    const double mean = kernel.meanSigmaS();
    const double ratio = mean > 0 ? std::min(sigmaS.average() / mean, BallKernel::kMaxDensityRatio) : 1.0;
    return sum * (ratio / ballVolume(r2));
}

void PhotonMap::forSpreadPhotons(size_t samples, int k, double maxRadius,
                                 const std::function<void(const Vec3 &, double)> &fn) const {
    const size_t n = size();
    if (k < 1 || n == 0) return;
    samples = std::min(n, samples);
    Scratch scratch(k);
    for (size_t s = 0; s < samples; ++s) {
        const Vec3 x = photons_[(2 * s + 1) * n / (2 * samples)].position() + origin_;
        const PhotonNeighbour *found = nullptr;
        if (nearest(x, k, scratch, found) < 2) continue;
        double r = std::sqrt(double(found[0].dist2));
        if (maxRadius > 0) r = std::min(r, maxRadius);
        fn(x, r);
    }
}

size_t PhotonMap::nearest(const Vec3 &x, int k, Scratch &scratch, const PhotonNeighbour *&found) const {
    found = nullptr;
    if (!index_ || k < 1) return 0;
    Scratch::Impl &s = *scratch.impl;
    if (s.k != k) s = Scratch::Impl(k);
    const size_t n = index_->query(x - origin_, s);
    found = s.result.entries();
    return n;
}

}  // namespace vdbp
