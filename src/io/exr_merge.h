// vdb_photon — assembling the tiles of one render (`vdb_photon merge`, docs/farm.md).
//
// Each tile is an EXR written by `render --tile I/N` or `--crop`: its data window is the tile,
// its display window the full image. The merge checks that the tiles come from one render (the
// same vdbp/image_hash, display window and channels), that none overlaps another and that
// together they cover the display window; then it copies every channel (beauty and AOVs, in
// the tiles' own pixel types, so bits are kept) into one image whose data window is the display
// window, with the first tile's header (minus the tile's own window attributes).
#pragma once

#include <string>
#include <vector>

namespace vdbp {

/// @brief What mergeExrTiles() did.
struct MergeResult {
    int width = 0, height = 0;
    size_t channels = 0;
};

/// @brief Merges @p tiles into @p output (written atomically, like every output).
/// @throw vdbp::Error(kExitBadInput) naming the tile for an unreadable file, tiles of different
///        renders, overlapping tiles or tiles that leave pixels uncovered;
///        Error(kExitOutputFailure) when the output cannot be written.
MergeResult mergeExrTiles(const std::vector<std::string> &tiles, const std::string &output);

}  // namespace vdbp
