// vdb_photon — a cheap structural check of a .vdb file before OpenVDB parses it.
//
// OpenVDB trusts every size and offset it reads: a truncated last grid reads as garbage, and a
// flipped byte in a string length makes it allocate up to 4 GiB per string. This walk reads only
// the header, the file metadata, the grid descriptors and each grid's metadata block, checking
// every length and offset against the file, so most damaged files are refused in microseconds.
// What it cannot see (node topology, compressed voxel data) is left to the read sandbox.
#pragma once

#include <cstdint>
#include <string>

namespace vdbp {

/// @brief Checks the layout of the VDB file @p path, @p fileSize bytes long.
/// @return "" when the layout is sound (or of an old format version this walk does not know),
///         else the reason, one line without the file name ("truncated or corrupt VDB file: ...").
std::string checkVdbFileLayout(const std::string &path, uint64_t fileSize);

}  // namespace vdbp
