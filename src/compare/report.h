// vdb_photon — the comparison report: metrics by name, --fail-above gates, table, JSON, CSV.
#pragma once

#include <iosfwd>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "compare/compare.h"

namespace vdbp {

/// One named number of a frame; absent when it could not be measured.
using Metric = std::pair<std::string, std::optional<double>>;

/// @brief Every metric of one frame, named `GRID.NAME` (`density.rms`) and `image.NAME`:
/// per grid active_a, active_b, min_a, max_a, mean_a, min_b, max_b, mean_b, mass_a, mass_b,
/// mass_delta (B − A), mass_ratio (B / A), mass_change (|B − A| / A), union_voxels,
/// differing_voxels, l1, rms, max_abs; per render relmse, mse, psnr, max_abs, over_threshold.
/// The same names are the CSV columns, the JSON keys and what --fail-above takes.
std::vector<Metric> frameMetrics(const FrameComparison &frame);

/// The metric names a grid has (without the `GRID.` prefix), and those of a render.
const std::vector<std::string> &gridMetricNames();
const std::vector<std::string> &imageMetricNames();

/// @brief Parses `--fail-above METRIC=VALUE`. METRIC is `GRID.NAME` with NAME one of
/// gridMetricNames() (the grid is any name; the last `.` splits) or `image.NAME`.
/// @throw vdbp::Error(kExitUsage) naming the argument when it does not parse.
Gate parseGate(const std::string &arg);

/// @brief Finds each gate's largest value over the frames and whether it exceeds the limit.
/// A gate never measured (no frame has the metric) counts as exceeded: a CI gate on a grid
/// that is missing must not pass. Returns true when any gate is exceeded.
bool evaluateGates(CompareReport &report);

/// The readable table: per frame, the statistics of each grid in A and B, the differences,
/// the notes and the image metrics; for sequences a summary of the worst frame per metric;
/// then the gates.
void printTable(const CompareReport &report, std::ostream &out);
/// The same report as one JSON document.
void printJson(const CompareReport &report, std::ostream &out);
/// One row per frame: frame, file_a, file_b, then one column per metric (frameMetrics()
/// names, in first-seen order); an absent metric is an empty cell.
void printCsv(const CompareReport &report, std::ostream &out);

}  // namespace vdbp
