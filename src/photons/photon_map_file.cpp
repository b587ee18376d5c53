#include "photons/photon_map_file.h"

#include "core/atomic_file.h"
#include "core/error.h"

#include <zlib.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <type_traits>

namespace vdbp {

namespace {

constexpr char kMagic[8] = {'V', 'D', 'B', 'P', 'P', 'M', 'A', 'P'};
constexpr uint64_t kByteOrderMark = 0x0102030405060708ULL;
constexpr size_t kHashBytes = 64;
constexpr size_t kHeaderBytes = 144;
static_assert(sizeof(Photon) == 18 && std::is_trivially_copyable_v<Photon>,
              "the photon-map file stores Photon's 18 packed bytes");

/// A header built or parsed field by field at fixed offsets.
struct Header {
    unsigned char bytes[kHeaderBytes] = {};
    template <class T> void put(size_t at, const T &v) { std::memcpy(bytes + at, &v, sizeof v); }
    template <class T> T get(size_t at) const {
        T v;
        std::memcpy(&v, bytes + at, sizeof v);
        return v;
    }
};

uint32_t crc(uint32_t c, const void *data, size_t n) {
    const auto *p = static_cast<const Bytef *>(data);
    while (n > 0) {  // zlib's crc32 takes at most 4 GiB at a time
        const uInt chunk = uInt(std::min<size_t>(n, size_t(1) << 30));
        c = uint32_t(crc32(c, p, chunk));
        p += chunk;
        n -= chunk;
    }
    return c;
}

Error badMap(const std::string &path, const std::string &what) {
    return inputError(path, what + " (regenerate it with `vdb_photon photons`)");
}

}  // namespace

void writePhotonMapFile(const std::string &path, const PhotonMapFile &map) {
    if (map.sceneHash.size() >= kHashBytes)
        throw Error(kExitOutputFailure, path + ": internal error: scene hash longer than 63 characters");
    Header h;
    std::memcpy(h.bytes, kMagic, sizeof kMagic);
    h.put<uint32_t>(8, kPhotonMapVersion);
    h.put<uint32_t>(12, uint32_t(sizeof(Photon)));
    h.put<uint64_t>(16, kByteOrderMark);
    std::memcpy(h.bytes + 24, map.sceneHash.data(), map.sceneHash.size());
    for (int c = 0; c < 3; ++c) h.put<double>(88 + 8 * c, map.origin[c]);
    h.put<uint64_t>(112, uint64_t(map.photons.size()));
    h.put<uint64_t>(120, map.emitted);
    h.put<double>(128, map.seconds);
    h.put<double>(136, map.multipleScatteringShare);
    uint32_t sum = crc(uint32_t(crc32(0L, Z_NULL, 0)), h.bytes, kHeaderBytes);
    sum = crc(sum, map.photons.data(), map.photons.size() * sizeof(Photon));

    AtomicOutputFile out(path);
    {
        std::ofstream f(out.tempPath(), std::ios::binary | std::ios::trunc);
        f.write(reinterpret_cast<const char *>(h.bytes), kHeaderBytes);
        f.write(reinterpret_cast<const char *>(map.photons.data()),
                std::streamsize(map.photons.size() * sizeof(Photon)));
        f.write(reinterpret_cast<const char *>(&sum), sizeof sum);
        f.flush();
        if (!f) throw Error(kExitOutputFailure, path + ": cannot write the photon map (disk full?)");
    }
    out.commit();
}

PhotonMapFile readPhotonMapFile(const std::string &path) {
    std::ifstream f(path, std::ios::binary | std::ios::ate);
    if (!f) throw inputError(path, "cannot open the photon map");
    const uint64_t size = uint64_t(f.tellg());
    f.seekg(0);
    // The magic and the version first: another version's header may have another length.
    Header h;
    constexpr size_t kVersionEnd = 12;
    if (size < kVersionEnd || !f.read(reinterpret_cast<char *>(h.bytes), kVersionEnd))
        throw badMap(path, "not a vdb_photon photon map (too short)");
    if (std::memcmp(h.bytes, kMagic, sizeof kMagic) != 0)
        throw badMap(path, "not a vdb_photon photon map (no VDBPPMAP magic)");
    PhotonMapFile m;
    m.version = h.get<uint32_t>(8);
    if (m.version != kPhotonMapVersion)
        throw badMap(path, "photon map format version " + std::to_string(m.version) + ", this vdb_photon reads version " +
                               std::to_string(kPhotonMapVersion));
    if (size < kHeaderBytes + 4 ||
        !f.read(reinterpret_cast<char *>(h.bytes + kVersionEnd), kHeaderBytes - kVersionEnd))
        throw badMap(path, "truncated header (" + std::to_string(size) + " bytes)");
    if (h.get<uint64_t>(16) != kByteOrderMark) throw badMap(path, "written with another byte order");
    if (h.get<uint32_t>(12) != sizeof(Photon))
        throw badMap(path, std::to_string(h.get<uint32_t>(12)) + " bytes a photon, expected " +
                               std::to_string(sizeof(Photon)));
    const char *hash = reinterpret_cast<const char *>(h.bytes + 24);
    m.sceneHash.assign(hash, strnlen(hash, kHashBytes));
    for (int c = 0; c < 3; ++c) m.origin[c] = h.get<double>(88 + 8 * c);
    const uint64_t count = h.get<uint64_t>(112);
    m.emitted = h.get<uint64_t>(120);
    m.seconds = h.get<double>(128);
    m.multipleScatteringShare = h.get<double>(136);
    if (!(m.multipleScatteringShare >= 0 && m.multipleScatteringShare <= 1) && m.multipleScatteringShare != -1)
        throw badMap(path, "multiple-scattering share " + std::to_string(m.multipleScatteringShare) +
                               " is not in [0, 1]");    if (count > (size - kHeaderBytes - 4) / sizeof(Photon) || kHeaderBytes + count * sizeof(Photon) + 4 != size)
        throw badMap(path, "truncated or padded: " + std::to_string(size) + " bytes for " +
                               std::to_string(count) + " photons");

    m.photons.resize(size_t(count));
    uint32_t stored = 0;
    if (!f.read(reinterpret_cast<char *>(m.photons.data()), std::streamsize(count * sizeof(Photon))) ||
        !f.read(reinterpret_cast<char *>(&stored), sizeof stored))
        throw badMap(path, "read error");
    uint32_t sum = crc(uint32_t(crc32(0L, Z_NULL, 0)), h.bytes, kHeaderBytes);
    sum = crc(sum, m.photons.data(), m.photons.size() * sizeof(Photon));
    if (sum != stored) throw badMap(path, "checksum mismatch: the file is corrupt");
    for (const Photon &p : m.photons)
        for (const PackedFloat &v : p.pos)
            if (!std::isfinite(float(v))) throw badMap(path, "a photon position is not finite");
    return m;
}

}  // namespace vdbp
