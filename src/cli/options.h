// vdb_photon — command-line options: one struct with defaults, validate(), and a print-back of
// the equivalent command line (OpenVDB's vdb_render does the same).
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace vdbp {

struct RenderOptions {
    std::string input;               ///< SCENE.json or FILE.vdb
    std::string output;              ///< OUT.exr
    std::string preview;             ///< optional PNG preview
    int frame = 1;
    std::optional<long long> photons;
    std::optional<int> spp;
    std::optional<int> threads;
    std::optional<unsigned long long> seed;
    std::optional<std::string> integrator;  ///< "photon" | "path"
    std::vector<std::string> sets;   ///< --set key.path=value
    std::vector<std::string> aovs;   ///< --aov direct,indirect,...
    std::string up = "y";            ///< quick look: the file's up axis
    std::optional<std::vector<int>> resolution;  ///< --resolution W H
    // Colour and output (docs/color.md).
    std::string ocio;                ///< --ocio PATH ("" = $OCIO, else the bundled config)
    std::string renderingSpace;      ///< --rendering-space ("" = the scene's, default ACEScg)
    std::string outputColorspace;    ///< --output-colorspace ("" = the rendering space)
    std::string display, view;       ///< preview display/view ("" = the config's defaults)
    bool half = false;               ///< --half
    std::string compression = "zip"; ///< --compression zip|piz|dwaa|none
    bool verbose = false, quiet = false;

    /// Returns an error message, or "" when the options are usable.
    std::string validate() const;
    /// The equivalent command line (printed under -v).
    std::string commandLine() const;
};

}  // namespace vdbp
