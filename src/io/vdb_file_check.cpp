// vdb_photon — structural check of a .vdb file (see vdb_file_check.h).
//
// The layout walked here (OpenVDB file format 222-224, io/Archive.cc and io/GridDescriptor.cc):
//   header      int64 magic, uint32 format version, uint32 library major, minor,
//               char has-offsets, 36-char UUID
//   metadata    uint32 count, then per entry: string name, string type, uint32 size, bytes
//   descriptors int32 grid count, then per grid: string name, string type, string instance parent,
//               int64 grid, block and end offsets (absent without offsets: grids are streamed)
//   each grid   at the grid offset: uint32 compression flags, its metadata (as above), then the
//               transform (string map type, then the map's numbers) and topology up to the block
//               offset, voxel buffers up to the end offset
// A string is a uint32 length and that many bytes. OpenVDB allocates a string's declared length
// (filled with spaces) before it reads a byte of it, so every string it would read before the
// topology is checked against the bytes that hold it here.
#include "io/vdb_file_check.h"

#include "io/read_sandbox.h"

#include <openvdb/io/GridDescriptor.h>
#include <openvdb/openvdb.h>

#include <fstream>

namespace vdbp {

namespace {

/// The oldest format version of any released OpenVDB (1.0 wrote 222; 213 is the oldest layout
/// OpenVDB 10 still has code for). Anything older is a damaged version field.
constexpr uint32_t kOldestFormat = openvdb::OPENVDB_FILE_VERSION_ROOTNODE_MAP;

/// Reads little pieces of the file, each checked against a byte limit (the file's end or the
/// end of the region being walked).
class LayoutReader {
public:
    LayoutReader(const std::string &path, uint64_t fileSize)
        : in_(path, std::ios::binary), fileSize_(fileSize), limit_(fileSize) {}

    bool good() const { return bool(in_); }
    uint64_t pos() { return uint64_t(in_.tellg()); }
    /// Bytes left before the current limit.
    uint64_t left() {
        const uint64_t p = pos();
        return p <= limit_ ? limit_ - p : 0;
    }
    void setLimit(uint64_t limit) { limit_ = std::min(limit, fileSize_); }
    bool seek(uint64_t offset) {
        if (offset > fileSize_) return false;
        in_.seekg(std::streamoff(offset));
        return bool(in_);
    }
    bool skip(uint64_t bytes) { return bytes <= left() && seek(pos() + bytes); }

    template <class T> bool read(T &value) {
        if (sizeof(T) > left()) return false;
        in_.read(reinterpret_cast<char *>(&value), sizeof(T));
        return bool(in_);
    }
    bool readString(std::string &s) {
        uint32_t size = 0;
        if (!read(size) || size > left()) return false;
        s.resize(size);
        return size == 0 || bool(in_.read(&s[0], size));
    }
    bool skipString() {
        uint32_t size = 0;
        return read(size) && skip(size);
    }
    /// A metadata block: count, then (name, type, size, bytes) per entry.
    bool skipMetadata() {
        uint32_t count = 0;
        if (!read(count) || uint64_t(count) * 12 > left()) return false;  // >= 12 bytes each
        for (uint32_t i = 0; i < count; ++i) {
            uint32_t bytes = 0;
            if (!skipString() || !skipString() || !read(bytes) || !skip(bytes)) return false;
        }
        return true;
    }

private:
    std::ifstream in_;
    uint64_t fileSize_, limit_;
};

/// The transform's map type: a registered map's name, read within the current limit (a
/// damaged length once made OpenVDB allocate and fill 4 GB before it said "Map is not
/// registered"). Empty when it is sound, else what is wrong.
std::string checkMapType(LayoutReader &in) {
    std::string type;
    if (!in.readString(type)) return "its transform is damaged (the map type's length runs past the grid)";
    openvdb::initialize();  // registers the map types; idempotent
    if (!openvdb::math::MapRegistry::isRegistered(type))
        return "its transform is damaged (unknown map type '" + oneLine(type, 40) + "')";
    return "";
}

}  // namespace

std::string checkVdbFileLayout(const std::string &path, uint64_t fileSize) {
    LayoutReader in(path, fileSize);
    if (!in.good()) return "";  // the open that follows reports it
    const std::string corrupt = "truncated or corrupt VDB file: ";
    const std::string badHeader = corrupt + "the file ends inside its header, or the header is damaged";

    // Step 1: header.
    int64_t magic = 0;
    uint32_t version = 0, libMajor = 0, libMinor = 0;
    if (fileSize == 0) return "empty file, not an OpenVDB file";
    if (fileSize < sizeof(magic))
        return "truncated or not an OpenVDB file: only " + std::to_string(fileSize) + " bytes";
    if (!in.read(magic) || magic != openvdb::OPENVDB_MAGIC)
        return "not an OpenVDB file (no VDB magic number at the start)";
    if (!in.read(version)) return badHeader;
    if (version > openvdb::OPENVDB_FILE_VERSION || version < kOldestFormat)
        return "unsupported or damaged VDB file: format version " + std::to_string(version) +
               " (this OpenVDB reads versions " + std::to_string(kOldestFormat) + " to " +
               std::to_string(openvdb::OPENVDB_FILE_VERSION) + ")";
    if (version < openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION) return "";  // trust OpenVDB
    char hasOffsets = 0;
    if (!in.read(libMajor) || !in.read(libMinor) || !in.read(hasOffsets) || !in.skip(36))
        return badHeader;

    // Step 2: file metadata.
    if (!in.skipMetadata()) return badHeader;

    // Step 3: grid descriptors. Without offsets (a file written as a stream) the grids follow
    // their descriptors, so only the first descriptor can be checked here.
    int32_t grids = 0;
    if (!in.read(grids) || grids < 0) return badHeader;
    for (int32_t g = 0; g < grids; ++g) {
        const std::string where = "grid " + std::to_string(g + 1) + " of " + std::to_string(grids);
        std::string name, type;
        int64_t gridPos = 0, blockPos = 0, endPos = 0;
        in.setLimit(fileSize);
        if (!in.readString(name) || !in.readString(type) || !in.skipString() || !in.read(gridPos) ||
            !in.read(blockPos) || !in.read(endPos))
            return corrupt + "the file ends inside the description of " + where;
        if (!hasOffsets) {  // the first grid follows: check its metadata, then stop
            uint32_t compression = 0;
            if (!in.read(compression) || !in.skipMetadata())
                return corrupt + "the metadata of grid 1 is damaged";
            const std::string map = checkMapType(in);
            if (!map.empty()) return corrupt + "grid 1: " + map;
            break;
        }
        const std::string shown =
            "grid '" + oneLine(openvdb::io::GridDescriptor::nameAsString(name), 80) + "'";
        if (endPos < 0 || uint64_t(endPos) > fileSize)
            return corrupt + shown + " should end at byte " + std::to_string(endPos) +
                   " but the file has only " + std::to_string(fileSize) + " bytes";
        const uint64_t next = in.pos();
        if (gridPos < int64_t(next) || blockPos < gridPos || endPos < blockPos)
            return corrupt + shown + " has inconsistent offsets";

        // Step 4: the grid's own metadata and its transform's map type, which must fit before its
        // topology and voxels.
        in.setLimit(uint64_t(blockPos));
        uint32_t compression = 0;
        if (!in.seek(uint64_t(gridPos)) || !in.read(compression) || !in.skipMetadata())
            return corrupt + "the metadata of " + shown + " is damaged";
        const std::string map = checkMapType(in);
        if (!map.empty()) return corrupt + shown + ": " + map;
        if (!in.seek(uint64_t(endPos))) return corrupt + shown + " has inconsistent offsets";
    }
    return "";
}

}  // namespace vdbp
