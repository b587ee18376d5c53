#include "photons/morton_order.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <utility>

namespace vdbp {

uint64_t mortonSpreadBits(uint64_t x) {
    x &= 0x1fffff;
    x = (x | x << 32) & 0x1f00000000ffffULL;
    x = (x | x << 16) & 0x1f0000ff0000ffULL;
    x = (x | x << 8) & 0x100f00f00f00f00fULL;
    x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
    x = (x | x << 2) & 0x1249249249249249ULL;
    return x;
}

namespace {

/// The key (code, index) read as 95 bits in 12 digits from the top: levels 0–6 are the code's
/// bits 62…7 eight at a time, level 7 its bits 6…0, levels 8–11 the index's 32 bits.
constexpr int kLevels = 12;
inline unsigned digit(int level, uint64_t code, uint32_t index) {
    if (level < 7) return unsigned(code >> (55 - 8 * level)) & 0xffu;
    if (level == 7) return unsigned(code) & 0x7fu;
    return unsigned(index >> (24 - 8 * (level - 8))) & 0xffu;
}

/// Runs at most this long are finished by insertion sort.
constexpr size_t kInsertionMax = 32;
/// Runs at least this long sort their buckets in parallel and count their digits in parallel.
constexpr size_t kParallelMin = size_t(1) << 15;
constexpr size_t kHistogramChunks = 16;

struct Run {
    Photon *p;
    uint64_t *c;
    uint32_t *i;
};

inline bool less(uint64_t ca, uint32_t ia, uint64_t cb, uint32_t ib) {
    return ca != cb ? ca < cb : ia < ib;
}

void insertionSort(const Run &r, size_t n) {
    for (size_t a = 1; a < n; ++a) {
        const Photon p = r.p[a];
        const uint64_t c = r.c[a];
        const uint32_t i = r.i[a];
        size_t b = a;
        for (; b > 0 && less(c, i, r.c[b - 1], r.i[b - 1]); --b) {
            r.p[b] = r.p[b - 1];
            r.c[b] = r.c[b - 1];
            r.i[b] = r.i[b - 1];
        }
        r.p[b] = p;
        r.c[b] = c;
        r.i[b] = i;
    }
}

using Counts = std::array<size_t, 256>;

Counts histogram(const Run &r, size_t n, int level) {
    Counts total{};
    if (n < kParallelMin) {
        for (size_t k = 0; k < n; ++k) ++total[digit(level, r.c[k], r.i[k])];
        return total;
    }
    std::array<Counts, kHistogramChunks> part{};
    tbb::parallel_for(size_t(0), kHistogramChunks, [&](size_t t) {
        const size_t k0 = n * t / kHistogramChunks, k1 = n * (t + 1) / kHistogramChunks;
        Counts &h = part[t];
        for (size_t k = k0; k < k1; ++k) ++h[digit(level, r.c[k], r.i[k])];
    });
    for (const Counts &h : part)
        for (size_t b = 0; b < 256; ++b) total[b] += h[b];
    return total;
}

/// Sorts the run of n by its digits from `level` on.
void sortRun(const Run &r, size_t n, int level) {
    if (n <= kInsertionMax) {
        insertionSort(r, n);
        return;
    }
    // Step 1: the first level at which the run's keys differ.
    Counts count{};
    for (;; ++level) {
        if (level == kLevels) return;  // every key equal
        count = histogram(r, n, level);
        if (*std::max_element(count.begin(), count.end()) < n) break;
    }
    // Step 2: American-flag permutation: each misplaced triple is swapped into the next free
    // slot of its bucket until the one that belongs here comes back.
    std::array<size_t, 257> start{};
    for (size_t b = 0; b < 256; ++b) start[b + 1] = start[b] + count[b];
    std::array<size_t, 256> head;
    std::copy(start.begin(), start.end() - 1, head.begin());
    for (unsigned b = 0; b < 256; ++b) {
        while (head[b] < start[b + 1]) {
            const size_t k = head[b];
            unsigned d = digit(level, r.c[k], r.i[k]);
            if (d == b) {
                ++head[b];
                continue;
            }
            Photon p = r.p[k];
            uint64_t c = r.c[k];
            uint32_t i = r.i[k];
            while (d != b) {
                const size_t dst = head[d]++;
                std::swap(p, r.p[dst]);
                std::swap(c, r.c[dst]);
                std::swap(i, r.i[dst]);
                d = digit(level, c, i);
            }
            r.p[k] = p;
            r.c[k] = c;
            r.i[k] = i;
            ++head[b];
        }
    }
    // Step 3: each bucket by the next digits (the buckets are disjoint: in parallel when large).
    if (level + 1 == kLevels) return;
    auto bucket = [&](size_t b) {
        const size_t s = start[b], m = start[b + 1] - s;
        if (m > 1) sortRun(Run{r.p + s, r.c + s, r.i + s}, m, level + 1);
    };
    if (n >= kParallelMin)
        tbb::parallel_for(size_t(0), size_t(256), bucket);
    else
        for (size_t b = 0; b < 256; ++b) bucket(b);
}

struct Bounds {
    float lo[3], hi[3];
};

}  // namespace

void sortByMortonKey(Photon *photons, uint64_t *code, uint32_t *index, size_t n) {
    if (n > 1) sortRun(Run{photons, code, index}, n, 0);
}

void sortAlongMortonCurve(std::vector<Photon> &photons, std::vector<uint64_t> *sortedCodes) {
    const size_t n = photons.size();
    if (sortedCodes) sortedCodes->assign(n, 0);
    if (n < 2) return;
    // Step 1: the bounding box (min and max are exact, so any split gives the same box).
    Bounds first;
    for (int c = 0; c < 3; ++c) first.lo[c] = first.hi[c] = photons[0].pos[c];
    const Bounds box = tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, n, 1 << 14), first,
        [&](const tbb::blocked_range<size_t> &r, Bounds b) {
            for (size_t k = r.begin(); k != r.end(); ++k)
                for (int c = 0; c < 3; ++c) {
                    const float v = photons[k].pos[c];
                    b.lo[c] = std::min(b.lo[c], v);
                    b.hi[c] = std::max(b.hi[c], v);
                }
            return b;
        },
        [](Bounds a, const Bounds &b) {
            for (int c = 0; c < 3; ++c) a.lo[c] = std::min(a.lo[c], b.lo[c]), a.hi[c] = std::max(a.hi[c], b.hi[c]);
            return a;
        });
    // Step 2: the codes, 21 bits an axis.
    std::vector<uint64_t> code(n);
    std::vector<uint32_t> index(n);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 14), [&](const tbb::blocked_range<size_t> &r) {
        for (size_t k = r.begin(); k != r.end(); ++k) {
            uint64_t m = 0;
            for (int c = 0; c < 3; ++c) {
                const double extent = double(box.hi[c]) - double(box.lo[c]);
                const double u = extent > 0 ? (double(photons[k].pos[c]) - box.lo[c]) / extent : 0.0;
                m |= mortonSpreadBits(uint64_t(std::clamp(u, 0.0, 1.0) * double(0x1fffff))) << c;
            }
            code[k] = m;
            index[k] = uint32_t(k);
        }
    });
    // Step 3: sort the photons by (code, index), moving them with their keys.
    sortByMortonKey(photons.data(), code.data(), index.data(), n);
    if (sortedCodes) *sortedCodes = std::move(code);
}

}  // namespace vdbp
