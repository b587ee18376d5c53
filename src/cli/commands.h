// vdb_photon — the sub-commands; each returns an exit code or throws vdbp::Error.
#pragma once

#include "cli/options.h"

#include <string>

namespace CLI { class App; }

namespace vdbp {

int runRender(const RenderOptions &opts);
int runInfo(const std::string &file);
/// `vdb_photon photons SCENE -o F.photons` (cmd_photons.cpp): its options, and the command.
CLI::App *addPhotonsCommand(CLI::App &app, RenderOptions &opts);
int runPhotons(const RenderOptions &opts);
/// `vdb_photon merge TILE.exr... -o OUT.exr` (cmd_merge.cpp, docs/farm.md).
int runMerge(const MergeOptions &opts);
/// `vdb_photon --version`: this program and every library it links.
std::string versionText();

}  // namespace vdbp
