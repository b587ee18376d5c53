// vdb_photon — GridInfo through the read sandbox's pipe: the child that reads an untrusted
// .vdb file (vdb_reader.cpp, read_sandbox.h) reports the grids' summaries to the parent in this
// form. Same program on both ends, so the layout is the in-memory one; a short or garbled report
// throws Error(kExitRenderFailure).
#pragma once

#include "io/vdb_reader.h"

#include <string>
#include <vector>

namespace vdbp {

std::string encodeGridInfos(std::vector<GridInfo> infos);
std::vector<GridInfo> decodeGridInfos(const std::string &in);

}  // namespace vdbp
