// Writes the VDB seed corpus of the fuzz_vdb target: small files (a few KiB) cut out of the
// samples, so the fuzzer starts from real smoke and fire rather than from nothing.
//
// Usage: make_fuzz_seeds SOURCE_DIR OUT_DIR
// Each seed keeps a 6^3 box of voxels around the densest voxel of a sample's grids (the
// sample's transform, class and metadata kept) and is written with zip and blosc compression,
// as float and as half. (A grid costs ~9 KiB however few voxels it has: OpenVDB writes its
// upper nodes' masks uncompressed.) A few extra seeds cover what the samples lack:
// a vec3 grid, an unnamed grid, an empty grid and an active tile.
// Run by hand when the samples change (build-fuzz/tests/fuzz/make_fuzz_seeds . tests/fuzz/corpus/vdb);
// the output is committed.
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <cstdio>
#include <string>

namespace {

/// The part of @p grid inside a box of @p half voxels around its largest value.
openvdb::FloatGrid::Ptr cutAroundPeak(const openvdb::FloatGrid &grid, int half) {
    openvdb::Coord peak;
    float best = -1;
    for (auto it = grid.cbeginValueOn(); it; ++it)
        if (*it > best) {
            best = *it;
            peak = it.getCoord();
        }
    const openvdb::CoordBBox box(peak - openvdb::Coord(half), peak + openvdb::Coord(half - 1));
    openvdb::FloatGrid::Ptr cut = openvdb::gridPtrCast<openvdb::FloatGrid>(grid.copyGridWithNewTree());
    auto in = grid.getConstAccessor();
    auto acc = cut->getAccessor();
    for (auto ijk = box.begin(); ijk; ++ijk)
        if (in.isValueOn(*ijk)) acc.setValue(*ijk, in.getValue(*ijk));
    return cut;
}

void write(const std::string &path, const openvdb::GridPtrVec &grids, uint32_t compression) {
    openvdb::io::File file(path);
    file.setCompression(compression);
    file.write(grids);
    std::printf("%s\n", path.c_str());
}

}  // namespace

int main(int argc, char **argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: %s SOURCE_DIR OUT_DIR\n", argv[0]);
        return 2;
    }
    const std::string src = argv[1], out = argv[2];
    openvdb::initialize();

    // Step 1: boxes cut out of the samples.
    for (const char *sample : {"cloud", "fireball"}) {
        openvdb::io::File in(src + "/vdb_samples/" + sample + ".vdb");
        in.open(false);
        openvdb::GridPtrVec cuts;
        for (auto it = in.beginName(); it != in.endName(); ++it) {
            auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(in.readGrid(it.gridName()));
            if (grid && grid->getName() != "temperature") cuts.push_back(cutAroundPeak(*grid, 3));
        }
        in.close();
        const struct {
            const char *name;
            uint32_t flags;
        } modes[] = {{"zip", openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK},
                     {"blosc", openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK}};
        for (const auto &m : modes)
            if (std::string(sample) == "cloud" || std::string(m.name) == "blosc")
                write(out + "/" + sample + "_" + m.name + ".vdb", cuts, m.flags);
        for (auto &g : cuts) g->setSaveFloatAsHalf(true);
        write(out + "/" + sample + "_half_zip.vdb", cuts,
              openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK);
    }

    // Step 2: grid kinds the samples lack.
    auto vel = openvdb::Vec3SGrid::create();
    vel->setName("velocity");
    for (int i = 0; i < 6; ++i) vel->tree().setValue(openvdb::Coord(i, 0, 0), openvdb::Vec3s(1, 0, 0.5f * i));
    auto unnamed = openvdb::FloatGrid::create(0.0f);
    unnamed->setGridClass(openvdb::GRID_FOG_VOLUME);
    unnamed->tree().setValue(openvdb::Coord(1, 2, 3), 0.5f);
    auto tile = openvdb::FloatGrid::create(0.0f);
    tile->setName("density");
    tile->setGridClass(openvdb::GRID_FOG_VOLUME);
    tile->setTransform(openvdb::math::Transform::createLinearTransform(0.05));
    tile->tree().addTile(1, openvdb::Coord(0), 0.25f, true);
    tile->tree().setValue(openvdb::Coord(9, 9, 9), 1.0f);
    auto empty = openvdb::FloatGrid::create(0.0f);
    empty->setName("flame");
    const uint32_t zip = openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK;
    write(out + "/tile_and_empty.vdb", {tile, empty}, zip);
    write(out + "/vec3_and_unnamed.vdb", {vel, unnamed}, zip);
    return 0;
}
