// The Morton order of the photon map (photons/morton_order.h): the in-place parallel radix sort
// gives exactly std::sort's order of (code, index), ties in the code included, and moves each
// photon with its key; sortAlongMortonCurve gives the order of the comparison sort it replaced.
#include "core/rng.h"
#include "photons/morton_order.h"

#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <tuple>
#include <vector>

using namespace vdbp;

namespace {

/// A photon that remembers a slot number (in pos[0]; exact as a float below 2^24).
Photon slotPhoton(size_t slot) {
    Photon p;
    p.pos[0] = float(slot);
    p.pos[1] = p.pos[2] = 0.0f;
    return p;
}

/// Sorts (code, index) with sortByMortonKey and checks the result against std::sort.
void expectSortsLikeStdSort(std::vector<uint64_t> code, std::vector<uint32_t> index) {
    const size_t n = code.size();
    std::vector<std::tuple<uint64_t, uint32_t, size_t>> ref(n);
    std::vector<Photon> photons(n);
    for (size_t k = 0; k < n; ++k) {
        ref[k] = {code[k], index[k], k};
        photons[k] = slotPhoton(k);
    }
    std::sort(ref.begin(), ref.end());
    sortByMortonKey(photons.data(), code.data(), index.data(), n);
    size_t wrong = 0;
    for (size_t k = 0; k < n; ++k)
        wrong += code[k] != std::get<0>(ref[k]) || index[k] != std::get<1>(ref[k]) ||
                 float(photons[k].pos[0]) != float(std::get<2>(ref[k]));
    EXPECT_EQ(wrong, 0u) << "of " << n;
}

std::vector<uint32_t> shuffledIndices(size_t n, Rng &rng) {
    std::vector<uint32_t> v(n);
    std::iota(v.begin(), v.end(), 0u);
    for (size_t k = n; k-- > 1;) std::swap(v[k], v[size_t(rng.uniform() * double(k + 1))]);
    return v;
}

}  // namespace

TEST(MortonOrder, RadixSortIsStdSortWithTiesAtEveryDigit) {
    Rng rng(7, 1);
    for (size_t n : {size_t(0), size_t(1), size_t(2), size_t(31), size_t(33), size_t(1000), size_t(120000)}) {
        std::vector<uint64_t> code(n);
        for (size_t k = 0; k < n; ++k) {
            const double u = rng.uniform();
            const uint64_t full = (uint64_t(rng.next()) << 31 ^ rng.next()) & ((uint64_t(1) << 63) - 1);
            // A third full 63-bit codes, a third from 600 values (long runs of ties, resolved by
            // the index digits), a third sharing the top bits and differing only in the low ones.
            code[k] = u < 1.0 / 3 ? full : u < 2.0 / 3 ? uint64_t(rng.next() % 600) * 0x9e3779b97f4a7c1ULL % (uint64_t(1) << 63)
                                               : (uint64_t(0x5a5a5a5a5) << 28) | (full & 0x3ff);
        }
        expectSortsLikeStdSort(code, shuffledIndices(n, rng));
    }
}

TEST(MortonOrder, RadixSortOfOneCodeSortsByIndex) {
    Rng rng(8, 1);
    const size_t n = 70000;  // over the parallel threshold, all in one bucket at every code digit
    expectSortsLikeStdSort(std::vector<uint64_t>(n, 0x123456789abcdefULL), shuffledIndices(n, rng));
}

TEST(MortonOrder, SameOrderAsTheComparisonSortAtOneAndTwoThreads) {
    // Photons of a cloud with duplicate positions and a flat axis (z: extent 0, code bits 0).
    Rng rng(9, 1);
    const size_t n = 90000;
    std::vector<Photon> photons(n);
    for (size_t k = 0; k < n; ++k) {
        const double r = std::cbrt(rng.uniform()), a = 2 * kPi * rng.uniform();
        photons[k].pos[0] = float(r * std::cos(a) * 3 + 100);
        photons[k].pos[1] = float(r * std::sin(a) * 0.01);
        photons[k].pos[2] = 2.5f;
        for (int b = 0; b < 3; ++b) photons[k].power[b] = uint8_t(k >> (8 * b));  // tells them apart
        if (k > 0 && rng.uniform() < 0.2) {
            const size_t j = size_t(rng.uniform() * double(k));
            for (int c = 0; c < 3; ++c) photons[k].pos[c] = photons[j].pos[c];
        }
    }
    // The reference: the codes as PhotonMap computed them, std::sort of the indices, a gather.
    float lo[3], hi[3];
    for (int c = 0; c < 3; ++c) lo[c] = hi[c] = photons[0].pos[c];
    for (const Photon &p : photons)
        for (int c = 0; c < 3; ++c) lo[c] = std::min(lo[c], float(p.pos[c])), hi[c] = std::max(hi[c], float(p.pos[c]));
    std::vector<uint64_t> code(n);
    for (size_t k = 0; k < n; ++k)
        for (int c = 0; c < 3; ++c) {
            const double extent = double(hi[c]) - double(lo[c]);
            const double u = extent > 0 ? (double(photons[k].pos[c]) - lo[c]) / extent : 0.0;
            code[k] |= mortonSpreadBits(uint64_t(std::clamp(u, 0.0, 1.0) * double(0x1fffff))) << c;
        }
    std::vector<uint32_t> order(n);
    std::iota(order.begin(), order.end(), 0u);
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
        return code[a] != code[b] ? code[a] < code[b] : a < b;
    });
    size_t ties = 0;
    for (size_t k = 1; k < n; ++k) ties += code[order[k]] == code[order[k - 1]];
    EXPECT_GT(ties, n / 10);  // the duplicates: the index decides their order
    for (int threads : {1, 2}) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
        std::vector<Photon> sorted = photons;
        sortAlongMortonCurve(sorted);
        size_t wrong = 0;
        for (size_t k = 0; k < n; ++k)
            wrong += std::memcmp(&sorted[k], &photons[order[k]], sizeof(Photon)) != 0;
        EXPECT_EQ(wrong, 0u) << threads << " thread(s)";
    }
}
