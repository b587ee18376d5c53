// vdb_photon — OpenVDB file reading (see vdb_reader.h).
#include "io/vdb_reader.h"

#include "core/error.h"

#include <openvdb/io/File.h>
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/tree/LeafManager.h>

#include <tbb/parallel_reduce.h>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <ostream>
#include <sstream>
#include <type_traits>

namespace vdbp {

void initializeOpenVdb() {
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
}

namespace {

// ---------------------------------------------------------------------------------------------
// File checks before OpenVDB sees the file
// ---------------------------------------------------------------------------------------------

/// @brief Walks the file header and grid descriptors to check that every grid lies inside the
/// file. OpenVDB itself reads a truncated last grid without complaint and returns garbage, so
/// this is our only defence. Returns "" when the layout is sound (or too old to check), else
/// the complete reason for the error message.
std::string checkFileLayout(const std::string &path, uint64_t fileSize) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return "";  // the open below reports it
    auto read = [&](auto &value) {
        in.read(reinterpret_cast<char *>(&value), sizeof(value));
        return bool(in);
    };
    auto readString = [&](std::string &s) {
        uint32_t size = 0;
        if (!read(size)) return false;
        const uint64_t pos = uint64_t(in.tellg());
        if (uint64_t(size) > fileSize - pos) return false;
        s.resize(size);
        return size == 0 || bool(in.read(&s[0], size));
    };
    const std::string corrupt = "truncated or corrupt VDB file: ";
    const std::string truncatedHeader = corrupt + "the file ends inside its header";

    // 1) Header: magic, format version, library version, offsets flag, UUID (format >= 222).
    int64_t magic = 0;
    uint32_t version = 0, libMajor = 0, libMinor = 0;
    if (fileSize == 0) return "empty file, not an OpenVDB file";
    if (fileSize < sizeof(magic))
        return "truncated or not an OpenVDB file: only " + std::to_string(fileSize) + " bytes";
    if (!read(magic) || magic != openvdb::OPENVDB_MAGIC)
        return "not an OpenVDB file (no VDB magic number at the start)";
    if (!read(version)) return truncatedHeader;
    if (version < 222) return "";  // older layouts: trust OpenVDB
    char hasOffsets = 0;
    char uuid[36];
    if (!read(libMajor) || !read(libMinor) || !read(hasOffsets) || !in.read(uuid, 36))
        return truncatedHeader;
    if (!hasOffsets) return "";

    // 2) File-level metadata: count, then (name, type name, byte count, bytes) per entry.
    int32_t count = 0;
    if (!read(count) || count < 0) return truncatedHeader;
    for (int32_t i = 0; i < count; ++i) {
        std::string name, type;
        uint32_t bytes = 0;
        if (!readString(name) || !readString(type) || !read(bytes)) return truncatedHeader;
        if (uint64_t(bytes) > fileSize - uint64_t(in.tellg())) return truncatedHeader;
        in.seekg(bytes, std::ios::cur);
    }

    // 3) Grid descriptors: name, type, instance parent, then grid/block/end offsets.
    int32_t grids = 0;
    if (!read(grids) || grids < 0) return truncatedHeader;
    for (int32_t g = 0; g < grids; ++g) {
        std::string name, type, parent;
        int64_t gridPos = 0, blockPos = 0, endPos = 0;
        if (!readString(name) || !readString(type) || !readString(parent) || !read(gridPos) ||
            !read(blockPos) || !read(endPos))
            return corrupt + "the file ends inside the description of grid " +
                   std::to_string(g + 1) + " of " + std::to_string(grids);
        const std::string shown = openvdb::io::GridDescriptor::nameAsString(name);
        if (endPos < 0 || uint64_t(endPos) > fileSize)
            return corrupt + "grid '" + shown + "' should end at byte " +
                   std::to_string(endPos) + " but the file has only " + std::to_string(fileSize) +
                   " bytes";
        if (gridPos < int64_t(in.tellg()) || blockPos < gridPos || endPos < blockPos)
            return corrupt + "grid '" + shown + "' has inconsistent offsets";
        in.seekg(endPos);
    }
    return "";
}

/// Opens @p path for reading grids, with clear errors for every way that can fail.
std::unique_ptr<openvdb::io::File> openVdbFile(const std::string &path) {
    initializeOpenVdb();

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
    const std::string layout = checkFileLayout(path, uint64_t(st.st_size));
    if (!layout.empty()) throw inputError(path, layout);

    // Step 3: OpenVDB's header and descriptor parsing; no delayed loading, so errors surface
    // here and in readGrid rather than later during rendering.
    auto file = std::make_unique<openvdb::io::File>(path);
    try {
        file->open(/*delayLoad=*/false);
    } catch (const std::exception &e) {
        throw inputError(path, std::string("not a readable VDB file, corrupt or truncated "
                                           "(OpenVDB: ") + e.what() + ")");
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
        names += (names.empty() ? "" : ", ") + displayName(it.gridName());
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
        throw inputError(path, "grid '" + name +
                                   "' cannot be read, the file is corrupt or truncated (OpenVDB: " +
                                   e.what() + ")");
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
// Grid summaries
// ---------------------------------------------------------------------------------------------

std::string formatNumber(double v) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.6g", v);
    return buf;
}

/// Fills the value range and background text of a GridInfo; used through GridBase::apply.
struct ValueSummary {
    GridInfo &info;

    template <class T> static double magnitude(const T &v) {
        if constexpr (std::is_arithmetic_v<T>) {
            return double(v);
        } else {
            double s = 0;
            for (int i = 0; i < openvdb::VecTraits<T>::Size; ++i) s += double(v[i]) * double(v[i]);
            return std::sqrt(s);
        }
    }
    template <class T> static std::string text(const T &v) {
        if constexpr (std::is_same_v<T, bool>) {
            return v ? "true" : "false";
        } else if constexpr (std::is_arithmetic_v<T>) {
            return formatNumber(double(v));
        } else {
            std::string s = "(";
            for (int i = 0; i < openvdb::VecTraits<T>::Size; ++i)
                s += (i ? ", " : "") + formatNumber(double(v[i]));
            return s + ")";
        }
    }

    template <class GridT> void operator()(const GridT &grid) const {
        using V = typename GridT::ValueType;
        constexpr bool kScalar = std::is_arithmetic_v<V>;
        constexpr bool kVector = openvdb::VecTraits<V>::IsVec;
        if constexpr (kScalar || kVector) {
            info.background = text(grid.background());
            double lo = std::numeric_limits<double>::infinity(), hi = -lo;
            for (auto it = grid.cbeginValueOn(); it; ++it) {
                const double m = magnitude(*it);
                lo = std::min(lo, m);
                hi = std::max(hi, m);
            }
            if (lo <= hi) {
                if constexpr (std::is_same_v<V, bool>) {
                    info.valueMin = lo > 0 ? "true" : "false";
                    info.valueMax = hi > 0 ? "true" : "false";
                } else {
                    info.valueMin = formatNumber(lo);
                    info.valueMax = formatNumber(hi);
                }
            }
        }
    }
};

GridInfo summarise(const openvdb::GridBase &grid) {
    GridInfo info;
    info.name = grid.getName();
    info.type = grid.valueType();
    info.gridClass = openvdb::GridBase::gridClassToString(grid.getGridClass());
    info.voxelSize = grid.voxelSize();
    info.activeVoxels = grid.activeVoxelCount();
    info.memoryBytes = grid.memUsage();
    info.savedAsHalf = grid.saveFloatAsHalf();
    info.valueMin = info.valueMax = info.background = "-";
    info.worldMin = info.worldMax = openvdb::Vec3d(0.0);
    info.activeIndexBBox = grid.evalActiveVoxelBoundingBox();
    if (!info.activeIndexBBox.empty()) {
        const openvdb::BBoxd cells(info.activeIndexBBox.min().asVec3d() - 0.5,
                                   info.activeIndexBBox.max().asVec3d() + 0.5);
        const openvdb::BBoxd world = grid.transform().indexToWorld(cells);
        info.worldMin = world.min();
        info.worldMax = world.max();
    }
    grid.apply<openvdb::GridTypes>(ValueSummary{info});
    return info;
}

std::string formatBytes(uint64_t bytes) {
    char buf[32];
    if (bytes < 1024) std::snprintf(buf, sizeof(buf), "%llu B", (unsigned long long)bytes);
    else if (bytes < 1024 * 1024) std::snprintf(buf, sizeof(buf), "%.1f KiB", bytes / 1024.0);
    else if (bytes < (1ull << 30)) std::snprintf(buf, sizeof(buf), "%.1f MiB", bytes / 1048576.0);
    else std::snprintf(buf, sizeof(buf), "%.2f GiB", bytes / 1073741824.0);
    return buf;
}

std::string formatVec(const openvdb::Vec3d &v) {
    if (v.x() == v.y() && v.y() == v.z()) return formatNumber(v.x());
    return "(" + formatNumber(v.x()) + ", " + formatNumber(v.y()) + ", " + formatNumber(v.z()) +
           ")";
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Public entry points
// ---------------------------------------------------------------------------------------------

std::vector<GridInfo> readGridInfo(const std::string &file) {
    auto vdb = openVdbFile(file);
    std::vector<GridInfo> infos;
    for (auto it = vdb->beginName(); it != vdb->endName(); ++it) {
        auto grid = readGridChecked(*vdb, file, it.gridName(), /*metadataOnly=*/false);
        infos.push_back(summarise(*grid));
    }
    vdb->close();
    return infos;
}

ScalarGrid readScalarGrid(const std::string &file, const std::string &gridName,
                          const std::string &keyPath) {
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
    if (meta->getGridClass() == openvdb::GRID_LEVEL_SET)
        throw inputError(file, "grid " + shown +
                                   " is a level set (signed distance to a surface), not a fog "
                                   "volume of densities; convert it to a fog volume first" +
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

    // Step 3: values a density can not be.
    result.invalidValues = sanitizeValues(*result.grid);
    return result;
}

void printVdbInfo(const std::string &file, std::ostream &out) {
    const std::vector<GridInfo> infos = readGridInfo(file);
    out << file << ": " << infos.size() << (infos.size() == 1 ? " grid\n" : " grids\n");
    if (infos.empty()) return;

    // Build the cells, then pad each column to its widest entry.
    std::vector<std::vector<std::string>> rows = {{"name", "type", "class", "voxel size",
                                                   "active voxels", "memory", "value range",
                                                   "index bbox", "world bbox"}};
    for (const GridInfo &g : infos) {
        const auto &b = g.activeIndexBBox;
        const bool empty = g.empty();
        const bool isVector = g.type.compare(0, 3, "vec") == 0;
        rows.push_back({
            g.name.empty() ? "''" : g.name,
            g.type + (g.savedAsHalf ? " (half)" : ""),
            g.gridClass,
            formatVec(g.voxelSize),
            std::to_string(g.activeVoxels),
            formatBytes(g.memoryBytes),
            empty ? "-" : (isVector ? "|v| " : "") + g.valueMin + " .. " + g.valueMax,
            empty ? "empty"
                  : "[" + std::to_string(b.min().x()) + "," + std::to_string(b.min().y()) + "," +
                        std::to_string(b.min().z()) + "] .. [" + std::to_string(b.max().x()) +
                        "," + std::to_string(b.max().y()) + "," + std::to_string(b.max().z()) + "]",
            empty ? "empty" : "(" + formatNumber(g.worldMin.x()) + ", " +
                                  formatNumber(g.worldMin.y()) + ", " +
                                  formatNumber(g.worldMin.z()) + ") .. (" +
                                  formatNumber(g.worldMax.x()) + ", " +
                                  formatNumber(g.worldMax.y()) + ", " +
                                  formatNumber(g.worldMax.z()) + ")",
        });
    }
    std::vector<size_t> width(rows[0].size(), 0);
    for (const auto &row : rows)
        for (size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
    for (const auto &row : rows) {
        std::string line;
        for (size_t c = 0; c < row.size(); ++c) {
            line += row[c];
            if (c + 1 < row.size()) line += std::string(width[c] - row[c].size() + 2, ' ');
        }
        out << "  " << line << '\n';
    }
}

}  // namespace vdbp
