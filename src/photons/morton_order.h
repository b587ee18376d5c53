// vdb_photon — putting photons in Morton (Z-curve) order before the kd-tree is built over them.
//
// The order is the sort of (63-bit Morton code of the position in the photons' bounding box,
// index in pass 1's order): a total order on unique keys, so any correct sort gives the same
// permutation, whatever the algorithm or the thread count. This one is an in-place MSD radix
// sort (8-bit digits, American-flag permutation) that moves the photons along with their keys:
// one cache-friendly pass over the array per level (256 destinations at a time) instead of a
// comparison sort of indices followed by a random-access permutation of the photons. The
// buckets below the first level are sorted in parallel (TBB).
//
// Memory while it runs: the photons (18 bytes) + their codes (8) + their indices (4), 30 bytes a
// photon, no copy of the photons.
#pragma once

#include "photons/photon.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace vdbp {

/// Interleaves the low 21 bits of x with two zero bits between each (for a 63-bit Morton code).
uint64_t mortonSpreadBits(uint64_t x);

/// Reorders `photons` in place by (Morton code of their positions, original index). The codes
/// quantise each axis of the photons' bounding box to 21 bits; bit 3j + c of a code is bit j of
/// axis c's quantised coordinate. `sortedCodes`, when given, receives each photon's code in the
/// new order (ascending): where a run of photons sharing a code's top bits splits on the next
/// bit is a split of their cell's box at its middle (PhotonMap builds its forest there).
void sortAlongMortonCurve(std::vector<Photon> &photons, std::vector<uint64_t> *sortedCodes = nullptr);

/// The sort itself, for the tests: sorts the n triples (photons[i], code[i], index[i]) by
/// (code, index) ascending, in place. `index` values must be < 2^31 and (for a unique order)
/// distinct; equal (code, index) pairs are left in some order.
void sortByMortonKey(Photon *photons, uint64_t *code, uint32_t *index, size_t n);

}  // namespace vdbp
