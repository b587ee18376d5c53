// vdb_photon — command-line options: one struct with defaults, validate(), and a print-back of
// the equivalent command line (OpenVDB's vdb_render does the same).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace vdbp {

struct RenderOptions {
    std::string input;               ///< SCENE.json or FILE.vdb
    std::string output;              ///< OUT.exr
    std::string preview;             ///< optional PNG preview
    int frame = 1;
    // Frame sequences (docs/farm.md).
    std::string frames;              ///< --frames 1-100x2,150 ("" = the one --frame)
    bool inSequence = false;         ///< one frame of --frames (optionsForFrame sets it)
    bool skipExisting = false;       ///< --skip-existing: a frame whose output exists is left alone
    std::string missingFrames = "error"; ///< --missing-frames error|skip: a frame whose .vdb is missing
    // Part of the image (docs/farm.md): at most one of the two.
    std::string crop;                ///< --crop x0,y0,x1,y1 (x1, y1 exclusive)
    std::string tile;                ///< --tile I/N: band I (1..N) of N bands of rows
    std::string photonMap;           ///< render --photon-map F.photons: pass 1 from a file
    std::optional<long long> photons;
    std::optional<int> spp;
    std::optional<int> threads;
    std::optional<unsigned long long> seed;
    std::optional<std::string> integrator;  ///< "photon" | "path" | "single"
    std::optional<int> maxDepth;     ///< --max-depth N: render.max_bounces (1 = single scattering)
    std::vector<std::string> sets;   ///< --set key.path=value
    std::vector<std::string> aovs;   ///< --aov direct,indirect,...
    std::string up = "y";            ///< quick look: the file's up axis
    std::optional<std::vector<int>> resolution;  ///< --resolution W H (each 1..kMaxResolution)
    std::string maxMemory;           ///< --max-memory SIZE ("" = the machine's memory)
    bool levelSetAsFog = false;      ///< --levelset-as-fog
    // Colour and output (docs/color.md).
    std::string ocio;                ///< --ocio PATH ("" = $OCIO, else the bundled config)
    std::string renderingSpace;      ///< --rendering-space ("" = the scene's, default ACEScg)
    std::string outputColorspace;    ///< --output-colorspace ("" = the rendering space)
    std::string display, view;       ///< preview display/view ("" = the config's defaults)
    bool half = false;               ///< --half
    std::string compression = "zip"; ///< --compression zip|piz|dwaa|none
    bool verbose = false, quiet = false;

    /// Largest --resolution side. Scene files allow 65536 (docs/scene-format.md); the command
    /// line allows more so that the memory check, not this bound, refuses what does not fit.
    static constexpr int kMaxResolution = 1 << 20;
    /// Smallest --max-memory: the program alone takes ~45 MiB, and the VDB read sandbox's child
    /// (which gets the same limit) cannot start in much less.
    static constexpr uint64_t kMinMaxMemory = uint64_t(64) << 20;

    /// --crop's four numbers or --tile's I and N; false when the text does not parse.
    static bool parseCrop(const std::string &text, int out[4]);
    static bool parseTile(const std::string &text, int &index, int &count);

    /// Returns an error message, or "" when the options are usable.
    std::string validate() const;
    /// --max-memory in bytes, 0 when not given (validate() has checked it parses).
    uint64_t maxMemoryBytes() const;
    /// The equivalent command line (printed under -v).
    std::string commandLine() const;
};

/// `vdb_photon merge` (docs/farm.md).
struct MergeOptions {
    std::vector<std::string> tiles;  ///< TILE.exr...
    std::string output;              ///< -o OUT.exr
    bool quiet = false;
};

// Options several sub-commands share (render, photons, compare): one help text, one check and
// one message each; @p command ("render", "compare") starts the messages.

/// --threads N (0 = all).
void addThreadsOption(CLI::App &cmd, std::optional<int> &threads);
/// -v,--verbose and -q,--quiet; @p quietHelp says what -q leaves out.
void addVerbosityFlags(CLI::App &cmd, bool &verbose, bool &quiet, const std::string &quietHelp);
/// -v / -q in force: the log level and whether progress lines are printed.
void applyVerbosity(bool verbose, bool quiet);
/// --max-memory in force (@p bytes, 0 = the machine's memory): the memory limit, and the VDB
/// read sandbox's child limit when given, as a budget (a read over it is out of memory, exit 6).
void applyMaxMemory(uint64_t bytes);

/// "" when the value is usable, else the usage error.
std::string checkThreads(const std::string &command, const std::optional<int> &threads);
std::string checkIntegrator(const std::string &command, const std::optional<std::string> &integrator);
std::string checkResolution(const std::string &command, const std::optional<std::vector<int>> &resolution,
                            int maxSide);

/// @p s with ASCII letters in lower case (options whose values take either case: --up Z).
std::string lowerCase(std::string s);

}  // namespace vdbp
