// vdb_photon — one frame of `vdb_photon compare`: read the grids of A and B, compare them.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "compare/compare.h"

namespace vdbp {

/// @brief Compares the grids named in @p grids (all grids of A and B when empty: A's in file
/// order, then those only B has) of the files @p fileA and @p fileB.
///
/// Only the grids compared are read, through io/vdb_reader (readGridsAsStored: one sandbox child
/// a file, values as stored; the grids of A and of B are in memory together). A grid missing from
/// one file gets a note and the other's statistics; a mismatch of type, class, voxel size or
/// transform gets a note (B is resampled onto A's index space, see diffGrids()).
/// @throw vdbp::Error(kExitBadInput) naming the file when A or B cannot be read, or when a
///        grid of @p grids is in neither file (the message lists both files' grids).
FrameComparison compareFrame(const std::string &fileA, const std::string &fileB,
                             const std::vector<std::string> &grids, std::optional<int> frame);

}  // namespace vdbp
