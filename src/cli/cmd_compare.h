// vdb_photon compare — the options and entry point of the sub-command (docs/compare.md).
#pragma once

#include "cli/options.h"  // CLI::App, and the options compare shares with render

#include <optional>
#include <string>
#include <vector>

namespace vdbp {

struct CompareOptions {
    std::string a, b;                    ///< .vdb files or frame patterns
    std::string frames;                  ///< --frames, OpenCue syntax ("" = the frames on disk)
    std::vector<std::string> grids;      ///< --grids (empty = every grid of A and B)
    std::string scene;                   ///< --scene S.json: render A and B with it
    std::string outDir;                  ///< -o report_dir
    bool json = false, csv = false;      ///< stdout as JSON / CSV instead of the table
    std::vector<std::string> failAbove;  ///< --fail-above METRIC=VALUE
    bool noPlots = false;                ///< --no-plots
    double pixelThreshold = 0.05;        ///< --pixel-threshold
    // Render settings for --scene, the same for A and B (scene values otherwise).
    std::optional<int> spp, threads;
    std::optional<long long> photons;
    std::optional<unsigned long long> seed;
    std::optional<std::string> integrator;
    std::optional<std::vector<int>> resolution;
    std::vector<std::string> sets;
    std::string maxMemory;
    bool verbose = false, quiet = false;

    /// Returns an error message, or "" when the options are usable.
    std::string validate() const;
};

/// Adds the options of `compare` to @p cmd.
void addCompareOptions(CLI::App &cmd, CompareOptions &o);

/// `vdb_photon compare`: returns kExitOk, or kExitThresholdExceeded when a --fail-above limit
/// is exceeded; throws vdbp::Error otherwise.
int runCompare(const CompareOptions &o);

}  // namespace vdbp
