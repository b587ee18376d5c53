#include "io/grid_info_wire.h"

#include "core/error.h"

#include <cstring>
#include <type_traits>

namespace vdbp {

namespace {

// Fixed-size fields as their bytes, strings length-prefixed.
template <class T> void put(std::string &out, const T &v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out.append(reinterpret_cast<const char *>(&v), sizeof(T));
}
void put(std::string &out, const std::string &s) {
    put(out, uint64_t(s.size()));
    out += s;
}
template <class T> void get(const std::string &in, size_t &at, T &v) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (at + sizeof(T) > in.size()) throw Error(kExitRenderFailure, "short sandbox report");
    std::memcpy(&v, in.data() + at, sizeof(T));
    at += sizeof(T);
}
void get(const std::string &in, size_t &at, std::string &s) {
    uint64_t n = 0;
    get(in, at, n);
    if (n > in.size() - at) throw Error(kExitRenderFailure, "short sandbox report");
    s = in.substr(at, n);
    at += n;
}
template <class Io> void fields(GridInfo &g, Io &&io) {
    io(g.name), io(g.type), io(g.gridClass), io(g.voxelSize), io(g.activeIndexBBox);
    io(g.worldMin), io(g.worldMax), io(g.valueMin), io(g.valueMax), io(g.background);
    io(g.activeVoxels), io(g.memoryBytes), io(g.savedAsHalf);
}

}  // namespace

std::string encodeGridInfos(std::vector<GridInfo> infos) {
    std::string out;
    put(out, uint64_t(infos.size()));
    for (GridInfo &g : infos) fields(g, [&](const auto &v) { put(out, v); });
    return out;
}

std::vector<GridInfo> decodeGridInfos(const std::string &in) {
    size_t at = 0;
    uint64_t n = 0;
    get(in, at, n);
    if (n > in.size()) throw Error(kExitRenderFailure, "short sandbox report");
    std::vector<GridInfo> infos(n);
    for (GridInfo &g : infos) fields(g, [&](auto &v) { get(in, at, v); });
    return infos;
}

}  // namespace vdbp
