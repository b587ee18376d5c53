// vdb_photon_vdb_to_vol — write one float grid of a .vdb as a dense Mitsuba 3 ".vol" grid, for
// the Mitsuba peer of the time-against-error benchmark (tools/bench_error.py; Mitsuba reads no
// VDB).
//
//   vdb_photon_vdb_to_vol IN.vdb GRID OUT.vol
//
// The dense box is the grid's active voxel bounding box grown by one voxel of background on every
// side, so that Mitsuba's clamped trilinear lookups fall to the background outside. Mitsuba's
// grid samples sit at cell centres ((i + 0.5) / n of the box), OpenVDB's voxel centres at integer
// index coordinates, so the box written is [min − 0.5, max + 0.5] voxels in the grid's world
// space. The grid's transform must be a scale and translation (what Blender and our samples
// write); anything else is refused. Prints the world box as JSON on stdout:
//   {"bbox_min": [..], "bbox_max": [..], "res": [nx, ny, nz], "voxel": v}
// Exit codes: 0 ok, 2 usage, 3 bad input (file, grid, transform), 5 output not written.
#include <openvdb/openvdb.h>
#include <openvdb/io/File.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

int main(int argc, char **argv) {
    if (argc != 4) {
        std::fprintf(stderr, "usage: vdb_photon_vdb_to_vol IN.vdb GRID OUT.vol\n");
        return 2;
    }
    const std::string in = argv[1], gridName = argv[2], out = argv[3];
    openvdb::initialize();
    openvdb::FloatGrid::Ptr grid;
    try {
        openvdb::io::File file(in);
        file.open(false);
        openvdb::GridBase::Ptr base = file.readGrid(gridName);
        file.close();
        grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
        if (!grid) {
            std::fprintf(stderr, "vdb_photon_vdb_to_vol: %s: grid '%s' is not a float grid\n",
                         in.c_str(), gridName.c_str());
            return 3;
        }
    } catch (const std::exception &e) {
        std::fprintf(stderr, "vdb_photon_vdb_to_vol: %s: grid '%s': %s\n", in.c_str(),
                     gridName.c_str(), e.what());
        return 3;
    }
    const openvdb::math::Transform &xf = grid->transform();
    const openvdb::Vec3d vs = xf.voxelSize();
    bool axisAligned = xf.isLinear();
    if (axisAligned) {
        const openvdb::Mat4d m = xf.baseMap()->getAffineMap()->getMat4();
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c)
                if (r != c && std::abs(m(r, c)) > 1e-9 * vs.x()) axisAligned = false;
    }
    if (!axisAligned || std::abs(vs.x() - vs.y()) > 1e-9 * vs.x() ||
        std::abs(vs.x() - vs.z()) > 1e-9 * vs.x()) {
        std::fprintf(stderr, "vdb_photon_vdb_to_vol: %s: grid '%s': only a uniform scale and "
                             "translation can be written\n", in.c_str(), gridName.c_str());
        return 3;
    }
    openvdb::CoordBBox box = grid->evalActiveVoxelBoundingBox();
    if (box.empty()) box = openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(0));
    box.expand(1);
    const openvdb::Coord dim = box.dim();
    const int64_t nx = dim.x(), ny = dim.y(), nz = dim.z();
    std::vector<float> data(std::size_t(nx * ny * nz));
    auto acc = grid->getConstAccessor();
    for (int64_t z = 0; z < nz; ++z)
        for (int64_t y = 0; y < ny; ++y)
            for (int64_t x = 0; x < nx; ++x)
                data[std::size_t((z * ny + y) * nx + x)] =
                    acc.getValue(box.min() + openvdb::Coord(int(x), int(y), int(z)));
    const openvdb::Vec3d lo = xf.indexToWorld(box.min().asVec3d() - openvdb::Vec3d(0.5));
    const openvdb::Vec3d hi = xf.indexToWorld(box.max().asVec3d() + openvdb::Vec3d(0.5));

    // .vol: "VOL", version 3, encoding 1 (float32), xres, yres, zres, channels, bbox (6 floats),
    // then x fastest. Written to a temporary name and renamed, so nothing partial is left.
    const std::string tmp = out + ".tmp";
    std::FILE *f = std::fopen(tmp.c_str(), "wb");
    bool ok = f != nullptr;
    if (ok) {
        const char magic[4] = {'V', 'O', 'L', 3};
        const int32_t header[5] = {1, int32_t(nx), int32_t(ny), int32_t(nz), 1};
        const float bbox[6] = {float(lo.x()), float(lo.y()), float(lo.z()),
                               float(hi.x()), float(hi.y()), float(hi.z())};
        ok = std::fwrite(magic, 1, 4, f) == 4 && std::fwrite(header, 4, 5, f) == 5 &&
             std::fwrite(bbox, 4, 6, f) == 6 &&
             std::fwrite(data.data(), 4, data.size(), f) == data.size();
    }
    if (f && std::fclose(f) != 0) ok = false;
    if (!ok || std::rename(tmp.c_str(), out.c_str()) != 0) {
        std::remove(tmp.c_str());
        std::fprintf(stderr, "vdb_photon_vdb_to_vol: %s: could not write\n", out.c_str());
        return 5;
    }
    std::printf("{\"bbox_min\": [%.9g, %.9g, %.9g], \"bbox_max\": [%.9g, %.9g, %.9g], "
                "\"res\": [%lld, %lld, %lld], \"voxel\": %.9g}\n",
                lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z(), (long long)nx, (long long)ny,
                (long long)nz, vs.x());
    return 0;
}
