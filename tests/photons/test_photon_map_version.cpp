// A photon-map file of the previous format (version 2: 20-byte photons) is refused by this
// vdb_photon (version 3: 18-byte photons) with exit 3 and a line naming the file, both versions
// and what to do, before any photon is read.
#include "core/error.h"
#include "photons/photon_map_file.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

using namespace vdbp;

TEST(PhotonMapVersion, AVersionTwoFileIsRefusedWithExitThree) {
    test::TempDir dir;
    const std::string path = dir.file("old.photons");
    {
        // A version-2 header (magic, version 2, 20 bytes a photon, byte-order mark, hash,
        // origin, counts), one photon and a checksum: what the previous vdb_photon wrote.
        unsigned char h[136] = {};
        std::memcpy(h, "VDBPPMAP", 8);
        const uint32_t version = 2, bytes = 20;
        const uint64_t bom = 0x0102030405060708ULL, count = 1;
        std::memcpy(h + 8, &version, 4);
        std::memcpy(h + 12, &bytes, 4);
        std::memcpy(h + 16, &bom, 8);
        std::memcpy(h + 24, "v1:0123", 7);
        std::memcpy(h + 112, &count, 8);
        std::ofstream f(path, std::ios::binary);
        f.write(reinterpret_cast<const char *>(h), sizeof h);
        const char photon[20 + 4] = {};
        f.write(photon, sizeof photon);
    }
    ASSERT_EQ(kPhotonMapVersion, 3u);
    try {
        readPhotonMapFile(path);
        ADD_FAILURE() << "a version-2 photon map was read";
    } catch (const Error &e) {
        EXPECT_EQ(e.code(), kExitBadInput);
        const std::string msg = e.what();
        EXPECT_NE(msg.find(path), std::string::npos) << msg;
        EXPECT_NE(msg.find("version 2"), std::string::npos) << msg;
        EXPECT_NE(msg.find("reads version 3"), std::string::npos) << msg;
        EXPECT_NE(msg.find("vdb_photon photons"), std::string::npos) << msg;
        EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
}
