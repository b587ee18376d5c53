// vdb_photon — what `vdb_photon info` shows about a grid: its GridInfo summary, and the table.
#pragma once

#include "io/vdb_reader.h"

#include <openvdb/openvdb.h>

#include <ostream>
#include <string>

namespace vdbp {

/// Name, type, class, voxel size, active voxels and boxes, memory and the range of the active
/// values of a loaded grid (vector grids: of the magnitude).
GridInfo summariseGrid(const openvdb::GridBase &grid);

/// @brief Prints the `vdb_photon info FILE.vdb` table: one row per grid with name, type, class,
/// voxel size, active voxels, memory, value range, active bounding box in index and world space.
/// Empty grids show "empty" instead of a box.
/// @throw vdbp::Error(kExitBadInput) as readGridInfo().
void printVdbInfo(const std::string &file, std::ostream &out);

}  // namespace vdbp
