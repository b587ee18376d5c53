// vdb_photon info: the grids of a .vdb file.
#include "cli/commands.h"

#include "core/error.h"
#include "io/grid_summary.h"

#include <iostream>

namespace vdbp {

int runInfo(const std::string &file) {
    printVdbInfo(file, std::cout);
    return kExitOk;
}

}  // namespace vdbp
