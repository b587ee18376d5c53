// vdb_photon tests — the white furnace shared by tests/integrators/test_furnace.cpp (both
// integrators) and test_path_furnace.cpp (the path tracer's sweep): an albedo-1 cube inside a
// visible environment of radiance 1 must look like the environment, L = 1 everywhere.
#pragma once

#include "support/test_scenes.h"

#include <string>

namespace vdbp::test {

/// The cube: kFurnaceN³ voxels of kFurnaceVoxel, side 1 world unit, density 1.
constexpr int kFurnaceN = 16;
constexpr double kFurnaceVoxel = 1.0 / 16;

/// The cube's .vdb, written once per test process into a temporary directory.
const std::string &furnaceCubeVdb();

/// The furnace scene: the cube with σ_s giving optical depth `tau` across it, phase `g`, the
/// environment light, seen from +z slightly off-axis with the given field of view and a
/// res × res image.
SceneDesc furnaceScene(double g, double tau, RenderSettings::Integrator integrator, double fovDeg,
                       int res);

/// The image averaged over f × f blocks of pixels (RGBA only): a res·f image at spp / f² binned
/// by f has the per-pixel statistics of a res image at spp (the renderer's box filter; jittered
/// within each sub-pixel, so stratified) but f² × the tiles of 16 × 16 pixels the render loop
/// runs in parallel (an 8 × 8 image is one tile: one thread).
Image binPixels(const Image &img, int f);

/// A gtest name part for (g, tau): 0.9 → "g0p9", −0.9 → "gm0p9", 1e-3 → "tau0p001".
std::string furnaceCaseName(double g, double tau);

}  // namespace vdbp::test
