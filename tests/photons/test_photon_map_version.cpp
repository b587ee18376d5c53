// Photon-map files of earlier formats (version 2: 20-byte photons; version 3: 18-byte photons
// and a 136-byte header without the multiple-scattering share) are refused by this vdb_photon
// (version 4) with exit 3 and a line naming the file, both versions and what to do, before any
// photon is read.
#include "core/error.h"
#include "photons/photon_map_file.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

using namespace vdbp;

namespace {

/// A header of the given version (magic, version, bytes a photon, byte-order mark, hash,
/// origin, counts: the fields versions 2 and 3 share, 136 bytes), one photon and a checksum.
void writeOldMap(const std::string &path, uint32_t version, uint32_t photonBytes) {
    unsigned char h[136] = {};
    std::memcpy(h, "VDBPPMAP", 8);
    const uint64_t bom = 0x0102030405060708ULL, count = 1;
    std::memcpy(h + 8, &version, 4);
    std::memcpy(h + 12, &photonBytes, 4);
    std::memcpy(h + 16, &bom, 8);
    std::memcpy(h + 24, "v1:0123", 7);
    std::memcpy(h + 112, &count, 8);
    std::ofstream f(path, std::ios::binary);
    f.write(reinterpret_cast<const char *>(h), sizeof h);
    const std::string photon(photonBytes + 4, '\0');
    f.write(photon.data(), std::streamsize(photon.size()));
}

}  // namespace

TEST(PhotonMapVersion, EarlierVersionsAreRefusedWithExitThree) {
    ASSERT_EQ(kPhotonMapVersion, 4u);
    test::TempDir dir;
    for (const auto &[version, bytes] : {std::pair<uint32_t, uint32_t>{2, 20}, {3, 18}}) {
        const std::string path = dir.file("v" + std::to_string(version) + ".photons");
        writeOldMap(path, version, bytes);
        try {
            readPhotonMapFile(path);
            ADD_FAILURE() << "a version-" << version << " photon map was read";
        } catch (const Error &e) {
            EXPECT_EQ(e.code(), kExitBadInput);
            const std::string msg = e.what();
            EXPECT_NE(msg.find(path), std::string::npos) << msg;
            EXPECT_NE(msg.find("version " + std::to_string(version)), std::string::npos) << msg;
            EXPECT_NE(msg.find("reads version 4"), std::string::npos) << msg;
            EXPECT_NE(msg.find("vdb_photon photons"), std::string::npos) << msg;
            EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
        }
    }
}
