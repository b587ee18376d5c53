// vdb_photon — reading OpenVDB files: one scalar grid for rendering, or a summary of all grids.
//
// This is the loader boundary of the house rules: every OpenVDB exception is caught here and
// rethrown as one vdbp::Error line naming the file (and grid / scene key). Nothing here runs in a
// per-sample path.
//
// Files are untrusted: OpenVDB 10 can abort, exhaust memory or spin on a damaged file. So every
// read is first done in a sandboxed child process (io/read_sandbox.h, under a memory and a time
// limit), and a child that crashed, ran out of memory or timed out becomes one error line
// (kExitBadInput). See docs/robustness.md; VDBP_NO_SANDBOX=1 or setVdbReadPolicy() turn it off.
#pragma once

#include <openvdb/openvdb.h>

#include <cstdint>
#include <string>
#include <vector>

namespace vdbp {

/// @brief What `vdb_photon info` shows about one grid of a file.
struct GridInfo {
    std::string name;             ///< grid name ("" for an unnamed grid)
    std::string type;             ///< value type: "float", "double", "vec3s", "bool", ...
    std::string gridClass;        ///< "fog volume", "level set", "staggered", "unknown"
    openvdb::Vec3d voxelSize;     ///< world units
    /// Active voxels (tiles included), in index space; inverted (min > max) when empty.
    openvdb::CoordBBox activeIndexBBox;
    /// World-space box enclosing the active voxels' cells (each voxel covers index ±0.5);
    /// equal to (0,0,0) for an empty grid.
    openvdb::Vec3d worldMin, worldMax;
    /// Range of active values, as text; vector grids give the range of the magnitude;
    /// "-" for an empty grid or a type without an order.
    std::string valueMin, valueMax;
    std::string background;       ///< the background (inactive) value, as text
    uint64_t activeVoxels = 0;    ///< active voxels, counting every voxel an active tile covers
    uint64_t memoryBytes = 0;     ///< in-memory size of the grid once loaded
    bool savedAsHalf = false;     ///< stored as 16-bit floats in the file

    bool empty() const { return activeVoxels == 0; }
};

/// @brief How VDB files are read.
/// @brief The least memory a sandbox child may use when the limit is automatic. Enough for any
/// sound file under ~12 MB (the real caches under 1.5 MB read within 50–85 MB), and small
/// enough that a damaged file which makes OpenVDB allocate without bound is refused in well
/// under a second, with the child under 512 MB resident, instead of the seconds and gigabytes
/// it takes the allocator to fill a larger limit.
constexpr uint64_t kSandboxMemoryFloor = uint64_t(384) << 20;

struct VdbReadPolicy {
    /// Read each file in a sandbox child first. Default: on, unless the environment variable
    /// VDBP_NO_SANDBOX is set to anything but "" or "0" when the policy is first used.
    bool sandbox = true;
    /// The child's memory limit in bytes; 0 = automatic: 32 x the file size, at least
    /// kSandboxMemoryFloor and otherwise at most 3/4 of physical memory. A front end with a
    /// memory budget sets it (`--max-memory`).
    uint64_t memoryBytes = 0;
    /// memoryBytes is the front end's memory budget (`--max-memory`), not a bound on what a
    /// sound file can need: a child that runs out of it is out of memory (kExitOutOfMemory),
    /// not a corrupt file (kExitBadInput). The automatic limit counts as a budget when it is 3/4
    /// of physical memory; a child killed by SIGKILL (the system's OOM killer) is always out of
    /// memory.
    bool memoryIsBudget = false;
    /// The child's time limit in seconds; 0 = automatic: 60 s + 1 s per 20 MB of file.
    double seconds = 0;
    /// Read a level set asked for as a density as a fog volume (openvdb::tools::sdfToFogVolume:
    /// 0 outside, rising to 1 over the inner half of the narrow band, 1 inside) instead of
    /// refusing it (`--levelset-as-fog`).
    bool levelSetAsFog = false;
};

/// The policy in force (thread-safe).
VdbReadPolicy vdbReadPolicy();
/// Replaces the policy for reads that start afterwards (thread-safe).
void setVdbReadPolicy(const VdbReadPolicy &policy);

/// @brief What the last read on this thread cost in its reader process (see VdbReadPolicy):
/// `ran` is false when no process ran (the sandbox is off, or the layout check refused the file
/// first); `seconds` is the process's wall time, `peakBytes` its peak resident memory.
struct ReaderProcessCost {
    bool ran = false;
    double seconds = 0;
    uint64_t peakBytes = 0;
    uint64_t limitBytes = 0;  ///< the memory limit it ran under
};
ReaderProcessCost lastReaderProcessCost();

/// @brief Reads every grid of @p file (fully, voxels included) and summarises it. With the
/// sandbox on, the file is read only in the child, which sends the summaries back.
/// @throw vdbp::Error(kExitBadInput) naming the file when it is missing, unreadable, not a VDB
///        file, corrupt or truncated, or when the OpenVDB reader crashed, exceeded the memory
///        limit or the time limit on it (see VdbReadPolicy).
/// @throw vdbp::Error(kExitInterrupted or 143) on SIGINT/SIGTERM while the child reads.
std::vector<GridInfo> readGridInfo(const std::string &file);

/// @brief A float scalar grid ready for a medium, and where it came from.
struct ScalarGrid {
    openvdb::FloatGrid::Ptr grid;
    std::string file, name;
    /// Values replaced by 0 because they were NaN, ±Inf or negative: active voxels (an active
    /// tile counts for every voxel it covers) plus 1 if the background was invalid. Invalid
    /// inactive values are replaced too but not counted.
    uint64_t invalidValues = 0;
};

/// @brief Reads only the grid named @p gridName from @p file (io::File::readGrid, not the whole
/// file) as a FloatGrid; a DoubleGrid is converted.
///
/// `""` names an unnamed grid (OpenVDB also calls it `[0]`). NaN, ±Inf and negative values are
/// replaced by 0 and counted. Thread-safe: calls for different files may run concurrently.
/// With the sandbox on (VdbReadPolicy), a child process reads the grid first and this process
/// reads it again only if the child succeeded.
/// @param keyPath the scene key that named the grid (e.g. `volumes[0].density_grid`), quoted in
///        errors about the grid; may be empty.
/// @throw vdbp::Error(kExitBadInput), one line, when the file is missing, unreadable, not a VDB
///        file, corrupt or truncated (with OpenVDB's reason); when no grid has that name (the
///        message lists the grids); when the grid is not a float/double scalar grid (names its
///        type) or is a level set rather than a fog volume (unless VdbReadPolicy::levelSetAsFog,
///        which converts it); when the OpenVDB reader crashed,
///        exceeded the memory or the time limit on the file ("corrupt VDB file (...)").
/// @throw vdbp::Error(kExitInterrupted or 143) on SIGINT/SIGTERM while the child reads.
ScalarGrid readScalarGrid(const std::string &file, const std::string &gridName,
                          const std::string &keyPath);

/// @brief One grid for readScalarGrids(): its name and the scene key that named it.
struct ScalarGridRequest {
    std::string name, keyPath;
};

/// @brief readScalarGrid() for several grids of one file, in the order given, with one sandbox
/// child for all of them (a child costs a fork, or ~35 ms of library loading once the process
/// has threads). Errors as readScalarGrid(): a grid that is missing or of the wrong type is
/// named; a crash, time-out or memory limit in the child names every grid asked for.
std::vector<ScalarGrid> readScalarGrids(const std::string &file,
                                        const std::vector<ScalarGridRequest> &grids);

/// @brief Name, value type and class of one grid, from the file's metadata alone.
struct GridHeader {
    std::string name;       ///< as stored ("" for an unnamed grid)
    std::string type;       ///< "float", "double", "vec3s", ...
    std::string gridClass;  ///< "fog volume", "level set", ...
};

/// @brief What readGridsAsStored() read from one file.
struct StoredGrids {
    std::vector<GridHeader> headers;          ///< every grid of the file, in file order
    /// The grids asked for, in the order asked; null where the file has no grid of that name.
    std::vector<openvdb::GridBase::Ptr> grids;
    std::vector<std::string> names;           ///< the names asked for (every grid when none)
};

/// @brief Reads the grids named @p names from @p file as they are stored: any value type, values,
/// class and metadata untouched (no sanitising, no level-set conversion), for comparing caches,
/// where a negative or odd value is a difference to report, not to hide. Only those grids are
/// read (io::File::readGrid); an empty @p names reads every grid. One sandbox child checks the
/// headers and all the grids at once, then this process reads them.
/// @throw vdbp::Error(kExitBadInput) naming the file (and grid) as readScalarGrid().
StoredGrids readGridsAsStored(const std::string &file, const std::vector<std::string> &names);

/// Calls openvdb::initialize() exactly once, whatever the number of threads asking.
void initializeOpenVdb();

}  // namespace vdbp
