// vdb_photon merge: the tiles of one render (render --tile I/N or --crop) into one EXR.
#include "cli/commands.h"

#include "core/error.h"
#include "core/log.h"
#include "io/exr_merge.h"

namespace vdbp {

int runMerge(const MergeOptions &o) {
    if (o.output.size() < 4 || o.output.compare(o.output.size() - 4, 4, ".exr") != 0)
        throw Error(kExitUsage, "merge: -o " + o.output + ": the output must be an .exr file");
    for (const std::string &t : o.tiles)
        if (t == o.output) throw Error(kExitUsage, "merge: -o " + o.output + " is also one of the tiles");
    const MergeResult r = mergeExrTiles(o.tiles, o.output);
    info("vdb_photon: merged ", o.tiles.size(), " tiles into ", o.output, " (", r.width, "x", r.height, ", ",
         r.channels, " channels)");
    return kExitOk;
}

}  // namespace vdbp
