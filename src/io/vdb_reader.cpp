// vdb_photon — OpenVDB file reading (see vdb_reader.h).
#include "io/vdb_reader.h"

#include "core/error.h"
#include "core/log.h"
#include "core/memory.h"
#include "io/grid_info_wire.h"
#include "io/grid_summary.h"
#include "io/read_sandbox.h"
#include "io/vdb_file_check.h"

#include <openvdb/io/File.h>
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/tools/LevelSetUtil.h>
#include <openvdb/tree/LeafManager.h>

#include <tbb/parallel_reduce.h>

#include <csignal>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <new>
#include <ostream>
#include <shared_mutex>
#include <sstream>
#include <type_traits>

namespace vdbp {

void initializeOpenVdb() {
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
}

namespace {

// ---------------------------------------------------------------------------------------------
// Opening a file and reading grids, with one-line errors
// ---------------------------------------------------------------------------------------------

/// What OpenVDB said, fit for an error line: printable, one line, at most ~200 characters (some
/// of its messages quote megabytes of whatever the file held).
std::string libraryText(const std::exception &e) {
    if (dynamic_cast<const std::bad_alloc *>(&e))
        return inSandboxChild() ? "out of memory within the reader's limit, see docs/robustness.md"
                                : "out of memory";
    return oneLine(e.what(), 200);
}

/// The checks that need no OpenVDB: the file exists, is readable, and its layout is sound.
/// Returns the file's size.
uint64_t checkFile(const std::string &path) {
    // Step 1: the file itself.
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0)
        throw inputError(path, errno == ENOENT
                                   ? std::string("no such file")
                                   : std::string("cannot open: ") + std::strerror(errno));
    if (S_ISDIR(st.st_mode)) throw inputError(path, "is a directory, not a .vdb file");
    if (::access(path.c_str(), R_OK) != 0)
        throw inputError(path, std::string("cannot read: ") + std::strerror(errno));

    // Step 2: our own layout check (catches truncation OpenVDB would read as garbage).
    const std::string layout = checkVdbFileLayout(path, uint64_t(st.st_size));
    if (!layout.empty()) throw inputError(path, layout);
    return uint64_t(st.st_size);
}

/// Opens @p path for reading grids, with clear errors for every way that can fail.
std::unique_ptr<openvdb::io::File> openVdbFile(const std::string &path) {
    initializeOpenVdb();
    checkFile(path);

    // OpenVDB's header and descriptor parsing; no delayed loading, so errors surface here and
    // in readGrid rather than later during rendering.
    auto file = std::make_unique<openvdb::io::File>(path);
    try {
        file->open(/*delayLoad=*/false);
    } catch (const std::exception &e) {
        throw inputError(path, "not a readable VDB file, corrupt or truncated (OpenVDB: " +
                                   libraryText(e) + ")");
    }
    return file;
}

/// Turns OpenVDB's "[0]"-style name of an unnamed grid into "''", quoting the others.
std::string displayName(const std::string &name) {
    if (name.size() >= 3 && name.front() == '[' && name.back() == ']' &&
        std::all_of(name.begin() + 1, name.end() - 1, [](char c) { return c >= '0' && c <= '9'; }))
        return "''";
    return name.empty() ? "''" : name;
}

/// "density, temperature, flame" — the grid names of an open file, for error messages.
std::string listGridNames(openvdb::io::File &file) {
    std::string names;
    for (auto it = file.beginName(); it != file.endName(); ++it)
        names += (names.empty() ? "" : ", ") + oneLine(displayName(it.gridName()), 80);
    return names.empty() ? "the file holds no grids" : "grids: " + names;
}

std::string keyHint(const std::string &keyPath) {
    return keyPath.empty() ? std::string() : "; check " + keyPath;
}

/// Reads one grid, turning OpenVDB exceptions into one-line input errors.
openvdb::GridBase::Ptr readGridChecked(openvdb::io::File &file, const std::string &path,
                                       const std::string &name, bool metadataOnly) {
    try {
        return metadataOnly ? file.readGridMetadata(name) : file.readGrid(name);
    } catch (const std::exception &e) {
        throw inputError(path, "grid '" + oneLine(name, 80) +
                                   "' cannot be read, the file is corrupt or truncated (OpenVDB: " +
                                   libraryText(e) + ")");
    }
}

// ---------------------------------------------------------------------------------------------
// Value fixes
// ---------------------------------------------------------------------------------------------

inline bool isInvalidDensity(float v) { return !(v >= 0.0f) || !std::isfinite(v); }

/// Replaces NaN, ±Inf and negative values by 0: leaf voxels (in parallel), tiles, background.
/// Returns the active voxels and background fixed (see ScalarGrid::invalidValues).
uint64_t sanitizeValues(openvdb::FloatGrid &grid) {
    using TreeT = openvdb::FloatTree;
    using LeafT = TreeT::LeafNodeType;
    TreeT &tree = grid.tree();

    // Step 1: voxels stored in leaves.
    openvdb::tree::LeafManager<TreeT> leaves(tree);
    uint64_t count = tbb::parallel_reduce(
        leaves.leafRange(), uint64_t(0),
        [](const openvdb::tree::LeafManager<TreeT>::LeafRange &range, uint64_t n) {
            for (auto leaf = range.begin(); leaf; ++leaf) {
                float *data = leaf->buffer().data();
                for (openvdb::Index i = 0; i < LeafT::SIZE; ++i) {
                    if (!isInvalidDensity(data[i])) continue;
                    data[i] = 0.0f;
                    if (leaf->isValueOn(i)) ++n;
                }
            }
            return n;
        },
        std::plus<uint64_t>());

    // Step 2: tiles of the root and internal nodes (stop above the leaf level).
    auto tile = tree.beginValueAll();
    tile.setMaxDepth(TreeT::ValueAllIter::LEAF_DEPTH - 1);
    for (; tile; ++tile) {
        if (!isInvalidDensity(*tile)) continue;
        if (tile.isValueOn()) count += tile.getVoxelCount();
        tile.setValue(0.0f);
    }

    // Step 3: the background (inactive values were fixed above, so no child update is needed).
    if (isInvalidDensity(tree.background())) {
        tree.root().setBackground(0.0f, /*updateChildNodes=*/false);
        ++count;
    }
    return count;
}

/// A FloatGrid with the values, transform and metadata of @p src.
openvdb::FloatGrid::Ptr toFloatGrid(const openvdb::DoubleGrid &src) {
    auto tree = std::make_shared<openvdb::FloatTree>(src.tree());  // value-converting deep copy
    auto grid = openvdb::FloatGrid::create(tree);
    grid->setTransform(src.transform().copy());
    for (auto meta = src.beginMeta(); meta != src.endMeta(); ++meta)
        grid->insertMeta(meta->first, *meta->second);
    return grid;
}

// ---------------------------------------------------------------------------------------------
// Direct reads (what the sandbox child runs, and the parent after it)
// ---------------------------------------------------------------------------------------------

std::vector<GridInfo> readGridInfoDirect(const std::string &file) {
    auto vdb = openVdbFile(file);
    std::vector<GridInfo> infos;
    for (auto it = vdb->beginName(); it != vdb->endName(); ++it) {
        auto grid = readGridChecked(*vdb, file, it.gridName(), /*metadataOnly=*/false);
        infos.push_back(summariseGrid(*grid));
    }
    vdb->close();
    return infos;
}

/// readScalarGrid() without the sandbox; @p fixValues false skips Step 4 (for the sandbox
/// child, which only proves that the read succeeds). @p levelSetAsFog converts a level set
/// (VdbReadPolicy::levelSetAsFog) instead of refusing it.
ScalarGrid readScalarGridDirect(const std::string &file, const std::string &gridName,
                                const std::string &keyPath, bool fixValues, bool levelSetAsFog) {
    auto vdb = openVdbFile(file);
    const std::string shown = "'" + gridName + "'";

    // Step 1: the grid exists, holds scalars and is a fog volume (checked on metadata only).
    if (!vdb->hasGrid(gridName))
        throw inputError(file, "no grid named " + shown + " (" + listGridNames(*vdb) + ")" +
                                   keyHint(keyPath));
    auto meta = readGridChecked(*vdb, file, gridName, /*metadataOnly=*/true);
    const std::string type = meta->valueType();
    if (type != "float" && type != "double")
        throw inputError(file, "grid " + shown + " holds " + type +
                                   " values, not a float or double scalar field" +
                                   keyHint(keyPath));
    const bool levelSet = meta->getGridClass() == openvdb::GRID_LEVEL_SET;
    if (levelSet && !levelSetAsFog)
        throw inputError(file, "grid " + shown +
                                   " is a level set (signed distance to a surface), not a fog "
                                   "volume of densities; convert it to a fog volume first, or "
                                   "render it as one with --levelset-as-fog" +
                                   keyHint(keyPath));

    // Step 2: the voxels, as floats.
    auto base = readGridChecked(*vdb, file, gridName, /*metadataOnly=*/false);
    vdb->close();
    ScalarGrid result;
    result.file = file;
    result.name = gridName;
    if (auto f = openvdb::GridBase::grid<openvdb::FloatGrid>(base)) {
        result.grid = f;
    } else if (auto d = openvdb::GridBase::grid<openvdb::DoubleGrid>(base)) {
        result.grid = toFloatGrid(*d);
    } else {
        throw inputError(file, "grid " + shown + " has unsupported tree type " + base->type() +
                                   keyHint(keyPath));
    }

    // Step 3: a level set becomes a fog volume: 0 outside, 1 inside (before Step 4, which would
    // zero its negative interior distances). The child converts too, so that a damaged level
    // set that upsets the conversion does so inside the sandbox.
    if (levelSet) {
        try {
            openvdb::tools::sdfToFogVolume(*result.grid);
        } catch (const std::exception &e) {
            throw inputError(file, "grid " + shown + ": level set cannot be converted to a fog "
                                   "volume (OpenVDB: " + libraryText(e) + ")" + keyHint(keyPath));
        }
    }

    // Step 4: values a density can not be.
    if (fixValues) result.invalidValues = sanitizeValues(*result.grid);
    return result;
}

StoredGrids readGridsAsStoredDirect(const std::string &file, const std::vector<std::string> &names) {
    auto vdb = openVdbFile(file);
    StoredGrids out;
    for (auto it = vdb->beginName(); it != vdb->endName(); ++it) {
        auto meta = readGridChecked(*vdb, file, it.gridName(), /*metadataOnly=*/true);
        out.headers.push_back({meta->getName(), meta->valueType(),
                               openvdb::GridBase::gridClassToString(meta->getGridClass())});
        if (names.empty()) out.names.push_back(meta->getName());
    }
    if (!names.empty()) out.names = names;
    for (const std::string &name : out.names)
        out.grids.push_back(vdb->hasGrid(name)
                                ? readGridChecked(*vdb, file, name, /*metadataOnly=*/false)
                                : openvdb::GridBase::Ptr());
    vdb->close();
    return out;
}

// ---------------------------------------------------------------------------------------------
// The sandbox: policy, limits, and turning a child's end into one error line
// ---------------------------------------------------------------------------------------------

std::mutex &policyMutex() {
    static std::mutex m;
    return m;
}

VdbReadPolicy &policyStore() {
    static VdbReadPolicy policy = [] {
        VdbReadPolicy p;
        const char *off = std::getenv("VDBP_NO_SANDBOX");
        p.sandbox = !(off && *off && std::string(off) != "0");
        return p;
    }();
    return policy;
}

ReaderProcessCost &lastCost() {
    thread_local ReaderProcessCost cost;
    return cost;
}

/// The limits for a child reading a file of @p fileBytes bytes (see VdbReadPolicy). @p budget
/// says what the memory limit is when running out of it means out of memory (the --max-memory
/// budget, 3/4 of the machine's memory); it is empty when the limit is the automatic bound on
/// what a sound file of this size needs (running out of it then means a corrupt file).
SandboxLimits limitsFor(const VdbReadPolicy &policy, uint64_t fileBytes, std::string &budget) {
    SandboxLimits limits;
    const uint64_t ram = uint64_t(::sysconf(_SC_PHYS_PAGES)) * uint64_t(::sysconf(_SC_PAGESIZE));
    const uint64_t machine = ram / 4 * 3;
    limits.memoryBytes = policy.memoryBytes
                             ? policy.memoryBytes
                             : std::max(kSandboxMemoryFloor, std::min(fileBytes * 32, machine));
    budget.clear();
    if (policy.memoryBytes && policy.memoryIsBudget)
        budget = "the --max-memory budget; raise --max-memory (or check the file: a corrupt one "
                 "can ask for any amount)";
    else if (!policy.memoryBytes && limits.memoryBytes == machine)
        budget = "3/4 of the machine's memory";
    limits.seconds = policy.seconds > 0 ? policy.seconds : 60.0 + double(fileBytes) / 20e6;
    return limits;
}

/// What a sandbox child does for @p request: the read, and the payload to report.
std::string sandboxWork(const std::vector<std::string> &request) {
    initializeOpenVdb();
    if (request.size() == 2 && request[0] == "info")
        return encodeGridInfos(readGridInfoDirect(request[1]));
    // "scalar FILE AS_FOG (GRID KEY)...": each grid in turn, the first failure reported.
    if (request.size() >= 5 && request.size() % 2 == 1 && request[0] == "scalar") {
        for (size_t i = 3; i + 1 < request.size(); i += 2)
            readScalarGridDirect(request[1], request[i], request[i + 1], /*fixValues=*/false,
                                 /*levelSetAsFog=*/request[2] == "levelset-as-fog");
        return std::string();
    }
    if (request.size() >= 2 && request[0] == "stored") {
        const std::vector<std::string> names(request.begin() + 2, request.end());
        readGridsAsStoredDirect(request[1], names);
        return std::string();
    }
    throw Error(kExitRenderFailure, "unknown sandbox request");
}

/// Runs @p request ("info FILE", "stored FILE GRID...", or "scalar FILE AS_FOG (GRID KEY)...") for @p file in a sandbox
/// child, forked or exec'd afresh (runSandboxed; sandboxWork() does the work); returns its
/// payload when it succeeded, else throws the one-line error for what happened. @p what names
/// the grid(s) ("grid 'density'").
std::string readInSandbox(const std::string &file, const std::string &what,
                          const std::vector<std::string> &request) {
    ReaderProcessCost &cost = lastCost();
    cost = ReaderProcessCost();
    const uint64_t bytes = checkFile(file);  // cheap refusals need no child
    std::string budget;
    const SandboxLimits limits = limitsFor(vdbReadPolicy(), bytes, budget);
    const SandboxOutcome r = runSandboxed([&] { return sandboxWork(request); }, limits, request);
    cost = {true, r.seconds, r.peakBytes, limits.memoryBytes};
    const std::string prefix = what.empty() ? std::string() : what + ": ";
    const std::string corrupt = prefix + "corrupt VDB file (the OpenVDB reader ";
    using S = SandboxOutcome::Status;
    verbose(file, ": ", what.empty() ? "" : what + " ",
            r.status == S::Ok ? "checked in a reader process (" : "refused by a reader process (",
            r.execd ? "started afresh" : "forked", ", ", int(r.seconds * 1000.0 + 0.5), " ms, peak ",
            formatBytes(r.peakBytes), " of a ", formatBytes(limits.memoryBytes), " limit)");
    switch (r.status) {
    case S::Ok:
        return r.payload;
    case S::Error:  // the child's vdbp::Error names the file; anything else gets it here
        throw Error(ExitCode(r.code), r.message.rfind(file + ": ", 0) == 0
                                          ? r.message
                                          : file + ": " + prefix + oneLine(r.message, 200));
    case S::OutOfMemory:
        // Out of memory (exit 6) when the system killed the child or the limit was a budget;
        // else the limit was the bound on what a sound file this size needs: a corrupt file.
        if (r.signal == SIGKILL)
            throw Error(kExitOutOfMemory,
                        file + ": " + prefix + "out of memory while reading: the reader process "
                        "was killed (SIGKILL), most likely by the system's out-of-memory killer");
        if (!budget.empty())
            throw Error(kExitOutOfMemory, file + ": " + prefix + "out of memory: reading needs more than " +
                                              formatBytes(limits.memoryBytes) + ", " + budget);
        throw inputError(file, corrupt + "needed more than " + formatBytes(limits.memoryBytes) +
                                   " of memory, the limit for a file of this size; if the file "
                                   "is sound, allow more with --max-memory)");
    case S::TimedOut:
        throw inputError(file, corrupt + "did not finish within " +
                                   std::to_string(int(limits.seconds)) + " s)");
    case S::Interrupted:
        throw Error(r.signal == SIGTERM ? ExitCode(143) : kExitInterrupted,
                    std::string("interrupted by ") + signalName(r.signal) + " while reading " +
                        file + "; no output written");
    case S::Crashed:
        break;
    }
    const std::string how = r.signal ? signalName(r.signal)
                                     : "exit status " + std::to_string(r.exitStatus);
    throw inputError(file, corrupt + "crashed: " + how +
                               (r.stderrHead.empty() ? "" : ": " + oneLine(r.stderrHead, 120)) +
                               ")");
}

/// The entry of a sandbox child exec'd afresh: runs before main in any program
/// that links this file, does the request's read, reports it and exits; elsewhere a no-op.
__attribute__((constructor)) void sandboxChildEntry() {
    std::vector<std::string> request;
    if (!sandboxChildRequest(request)) return;
    runSandboxChild([&] { return sandboxWork(request); });
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Public entry points
// ---------------------------------------------------------------------------------------------

VdbReadPolicy vdbReadPolicy() {
    std::lock_guard<std::mutex> lock(policyMutex());
    return policyStore();
}

void setVdbReadPolicy(const VdbReadPolicy &policy) {
    std::lock_guard<std::mutex> lock(policyMutex());
    policyStore() = policy;
}

ReaderProcessCost lastReaderProcessCost() { return lastCost(); }

std::vector<GridInfo> readGridInfo(const std::string &file) {
    initializeOpenVdb();
    lastCost() = ReaderProcessCost();
    if (inSandboxChild() || !vdbReadPolicy().sandbox) {
        std::shared_lock<std::shared_mutex> lock(forkGuard(), std::defer_lock);
        if (!inSandboxChild()) lock.lock();
        return readGridInfoDirect(file);
    }
    // The child's summaries are all the parent needs: the file is read once, in the child.
    return decodeGridInfos(readInSandbox(file, "", {"info", file}));
}

ScalarGrid readScalarGrid(const std::string &file, const std::string &gridName,
                          const std::string &keyPath) {
    return readScalarGrids(file, {{gridName, keyPath}}).front();
}

std::vector<ScalarGrid> readScalarGrids(const std::string &file,
                                        const std::vector<ScalarGridRequest> &grids) {
    initializeOpenVdb();
    lastCost() = ReaderProcessCost();
    const VdbReadPolicy policy = vdbReadPolicy();
    const bool asFog = policy.levelSetAsFog;
    if (!inSandboxChild() && policy.sandbox && !grids.empty()) {
        std::vector<std::string> request = {"scalar", file, asFog ? "levelset-as-fog" : ""};
        std::string what = grids.size() == 1 ? "grid " : "grids ";
        for (size_t i = 0; i < grids.size(); ++i) {
            request.push_back(grids[i].name);
            request.push_back(grids[i].keyPath);
            what += (i == 0 ? "'" : i + 1 == grids.size() ? " and '" : ", '") + grids[i].name + "'";
        }
        readInSandbox(file, what, request);
    }
    std::shared_lock<std::shared_mutex> lock(forkGuard(), std::defer_lock);
    if (!inSandboxChild()) lock.lock();
    std::vector<ScalarGrid> out;
    out.reserve(grids.size());
    for (const ScalarGridRequest &g : grids)
        out.push_back(readScalarGridDirect(file, g.name, g.keyPath, /*fixValues=*/true, asFog));
    return out;
}

StoredGrids readGridsAsStored(const std::string &file, const std::vector<std::string> &names) {
    initializeOpenVdb();
    lastCost() = ReaderProcessCost();
    if (!inSandboxChild() && vdbReadPolicy().sandbox) {
        std::vector<std::string> request = {"stored", file};
        request.insert(request.end(), names.begin(), names.end());
        readInSandbox(file, "", request);
    }
    std::shared_lock<std::shared_mutex> lock(forkGuard(), std::defer_lock);
    if (!inSandboxChild()) lock.lock();
    return readGridsAsStoredDirect(file, names);
}

}  // namespace vdbp
