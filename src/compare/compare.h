// vdb_photon — comparing two simulation caches: what a comparison finds, per grid and frame.
//
// The stages, one file pair each:
//   grid_stats   statistics of one grid (type, class, transform, active voxels and box,
//                min / max / mean, mass)
//   grid_diff    the difference of two grids over the union of their active voxels (B resampled
//                onto A's index space when the transforms differ)
//   image_metrics  relMSE, PSNR, pixels over a threshold of two renders; the difference images
//   frame_compare  one frame: reads the grids asked for (io/vdb_reader) and runs the above
//   report       the table, JSON and CSV, and every metric by name (`density.rms`)
// cli/cmd_compare.cpp drives them over frames, renders with --scene and gates with --fail-above.
//
// Everything here is deterministic: sums run per leaf and are added in leaf order, so a report
// is the same for any thread count. No value is NaN or Inf: what cannot be computed is absent
// (std::optional).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace vdbp {

using Vec3d3 = std::array<double, 3>;

/// @brief Statistics of one grid of one file (grid_stats.h).
struct GridStats {
    bool present = false;      ///< the file has a grid of that name
    std::string type;          ///< "float", "double", "vec3s", ...
    std::string gridClass;     ///< "fog volume", "level set", ...
    bool savedAsHalf = false;  ///< stored as 16-bit floats in the file
    /// Values this comparison understands: float/double scalars and vec3 (as magnitudes).
    bool numeric = false;
    bool vector = false;        ///< vec3: min / max / mean are of |v|, no mass
    Vec3d3 voxelSize{0, 0, 0};  ///< world units
    double voxelVolume = 0;     ///< world units³
    /// Index-to-world as a 4x4 row-major matrix with column vectors (a point p maps to M·p);
    /// absent when the transform is not affine (frustum).
    std::optional<std::array<double, 16>> indexToWorld;
    uint64_t activeVoxels = 0;  ///< active tiles count every voxel they cover
    std::array<int, 3> indexMin{0, 0, 0}, indexMax{0, 0, 0};  ///< active box (if any voxels)
    Vec3d3 worldMin{0, 0, 0}, worldMax{0, 0, 0};              ///< its cells in world space
    uint64_t nonFinite = 0;                ///< active NaN / ±Inf values, left out of min ... mass
    std::optional<double> min, max, mean;  ///< of the active values (absent when empty)
    std::optional<double> sum, mass;       ///< scalars: Σ active values, and × voxel volume
                                           ///< (no mass for level sets)
};

/// @brief The difference B − A of two grids over the union of their active voxels (grid_diff.h).
struct GridDiff {
    bool compared = false;         ///< false: the note says why (types differ, not numeric)
    bool resampled = false;        ///< B was resampled onto A's index space (box filter)
    uint64_t unionVoxels = 0;      ///< voxels active in A or (resampled) B
    uint64_t differingVoxels = 0;  ///< of those, where A and B differ at all
    uint64_t nonFiniteVoxels = 0;  ///< of those, where A or B is NaN / ±Inf (left out of L1...)
    double l1 = 0;                 ///< mean |B − A| over the union (|·| of the vector for vec3)
    double rms = 0;                ///< sqrt(mean |B − A|²) over the union
    double maxAbs = 0;             ///< max |B − A|
    std::optional<Vec3d3> maxAt;   ///< world position of the voxel centre where it is largest
    std::optional<std::array<int, 3>> maxAtIndex;  ///< the same voxel in A's index space
    double maxValueA = 0, maxValueB = 0;           ///< A and B there (magnitudes for vec3)
};

/// @brief One grid of one frame, in A and in B.
struct GridComparison {
    std::string name;
    GridStats a, b;
    bool transformsMatch = true;  ///< A's and B's index-to-world transforms are equal
    GridDiff diff;
    std::vector<std::string> notes;  ///< "missing in B", "voxel size differs: ...", ...
};

/// @brief Two renders of one frame (image_metrics.h). B is measured against A, the reference.
struct ImageMetrics {
    int width = 0, height = 0;
    /// Mean over pixels and RGB of (b − a)² / (a² + 0.01).
    double relMse = 0;
    double mse = 0;  ///< mean over pixels and RGB of (b − a)²
    /// 10·log10(peak² / mse), peak the largest RGB value of A (at least 1e-6); absent when the
    /// images are identical (PSNR infinite).
    std::optional<double> psnr;
    double maxAbs = 0;        ///< largest |b − a| over pixels and RGB
    double threshold = 0.05;  ///< per-channel relative error that makes a pixel "over"
    /// Fraction of pixels where some channel has |b − a| / sqrt(a² + 0.01) > threshold.
    double overThreshold = 0;
    double heatmapScale = 0;  ///< the ± luminance difference at the ends of the heatmap
    /// Files written for this frame (key → path): a, b, a_png, b_png, difference, side_by_side,
    /// heatmap.
    std::vector<std::pair<std::string, std::string>> files;
};

/// @brief One frame of the comparison.
struct FrameComparison {
    std::optional<int> frame;  ///< absent when A and B are single files, not patterns
    std::string fileA, fileB;
    std::vector<GridComparison> grids;
    std::optional<ImageMetrics> image;
};

/// @brief A `--fail-above METRIC=VALUE` gate and what it found.
struct Gate {
    std::string metric;  ///< "density.rms", "image.relmse", ...
    double limit = 0;
    bool exceeded = false;
    std::optional<double> worst;  ///< the largest value over the frames (absent: never measured)
    std::optional<int> worstFrame;
};

/// @brief The whole comparison.
struct CompareReport {
    std::string a, b;  ///< as given (files or frame patterns)
    std::vector<FrameComparison> frames;
    std::vector<Gate> gates;
    std::vector<std::string> notes;  ///< about the run (frames only in A, plots skipped, ...)
    std::vector<std::pair<std::string, std::string>> files;  ///< report files (csv, plots)
};

}  // namespace vdbp
