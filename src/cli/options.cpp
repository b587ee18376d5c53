#include "cli/options.h"

#include "cli/frame_steps.h"  // endsWith
#include "core/log.h"
#include "core/memory.h"
#include "core/progress.h"
#include "io/vdb_reader.h"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <sstream>

namespace vdbp {

bool RenderOptions::parseCrop(const std::string &text, int out[4]) {
    char tail = 0;
    return std::sscanf(text.c_str(), "%d,%d,%d,%d%c", &out[0], &out[1], &out[2], &out[3], &tail) == 4;
}

bool RenderOptions::parseTile(const std::string &text, int &index, int &count) {
    char tail = 0;
    return std::sscanf(text.c_str(), "%d/%d%c", &index, &count, &tail) == 2;
}

std::string RenderOptions::validate() const {
    if (input.empty()) return "render: missing the scene file or .vdb file";
    if (output.empty()) return "render: missing -o OUT.exr";
    if (!endsWith(output, ".exr"))
        return "render: -o " + output + ": the output must be an .exr file" +
               (endsWith(output, ".png") ? " (an 8-bit display image comes with it: -o OUT.exr --preview " + output + ")"
                                         : "");
    if (!preview.empty() && !endsWith(preview, ".png"))
        return "render: --preview " + preview + ": the preview must be a .png file";
    if (missingFrames != "error" && missingFrames != "skip")
        return "render: --missing-frames must be 'error' or 'skip', not '" + missingFrames + "'";
    int crop4[4], ti = 0, tn = 0;
    if (!crop.empty() && !tile.empty()) return "render: give --crop or --tile, not both";
    if (!crop.empty() && (!parseCrop(crop, crop4) || crop4[0] < 0 || crop4[1] < 0 ||
                          crop4[2] <= crop4[0] || crop4[3] <= crop4[1]))
        return "render: --crop " + crop + ": expected x0,y0,x1,y1 with 0 <= x0 < x1 and 0 <= y0 < y1 "
               "(pixels, top-left origin, x1 and y1 exclusive)";
    if (!tile.empty() && (!parseTile(tile, ti, tn) || tn < 1 || ti < 1 || ti > tn))
        return "render: --tile " + tile + ": expected I/N with 1 <= I <= N (tile I of N bands of rows)";
    if (photons && *photons < 0) return "render: --photons must be >= 0";
    if (photons && *photons > 4000000000LL) return "render: --photons must be <= 4e9";
    if (spp && *spp < 1) return "render: --spp must be >= 1";
    if (spp && *spp > 1000000) return "render: --spp must be <= 1000000";
    if (std::string err = checkThreads("render", threads); !err.empty()) return err;
    if (std::string err = checkIntegrator("render", integrator); !err.empty()) return err;
    if (maxDepth && *maxDepth < 0) return "render: --max-depth must be >= 0";
    if (up != "y" && up != "z") return "render: --up must be 'y' or 'z' (either case), not '" + up + "'";
    if (std::string err = checkResolution("render", resolution, kMaxResolution); !err.empty()) return err;
    if (!maxMemory.empty() && !parseByteSize(maxMemory))
        return "render: --max-memory " + maxMemory +
               ": not a size (bytes, or a number with K, M, G or T: 8G, 512M, 1.5G)";
    if (!maxMemory.empty() && maxMemoryBytes() < kMinMaxMemory)
        return "render: --max-memory " + maxMemory + ": below " + formatBytes(kMinMaxMemory) +
               ", less than the program itself takes";
    for (const std::string &a : aovs)
        if (a != "direct" && a != "indirect" && a != "emission" && a != "background" &&
            a != "transmittance" && a != "depth")
            return "render: --aov: unknown AOV '" + a +
                   "' (direct, indirect, emission, transmittance, background, depth)";
    if (compression != "zip" && compression != "piz" && compression != "dwaa" && compression != "none")
        return "render: --compression must be zip, piz, dwaa or none, not '" + compression + "'";
    for (const std::string &s : sets)
        if (s.find('=') == std::string::npos) return "render: --set " + s + ": expected key.path=value";
    return "";
}

std::string lowerCase(std::string s) {
    for (char &c : s)
        if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
    return s;
}

uint64_t RenderOptions::maxMemoryBytes() const {
    if (maxMemory.empty()) return 0;
    return parseByteSize(maxMemory).value_or(0);
}

std::string RenderOptions::commandLine() const {
    std::ostringstream os;
    os << "vdb_photon render " << input << " -o " << output << " --frame " << frame;
    if (!frames.empty()) os << " --frames " << frames;
    if (skipExisting) os << " --skip-existing";
    if (missingFrames != "error") os << " --missing-frames " << missingFrames;
    if (!crop.empty()) os << " --crop " << crop;
    if (!tile.empty()) os << " --tile " << tile;
    if (!photonMap.empty()) os << " --photon-map " << photonMap;
    if (!preview.empty()) os << " --preview " << preview;
    if (photons) os << " --photons " << *photons;
    if (spp) os << " --spp " << *spp;
    if (threads) os << " --threads " << *threads;
    if (seed) os << " --seed " << *seed;
    if (integrator) os << " --integrator " << *integrator;
    if (maxDepth) os << " --max-depth " << *maxDepth;
    for (const std::string &s : sets) os << " --set '" << s << "'";
    for (const std::string &a : aovs) os << " --aov " << a;
    if (resolution) os << " --resolution " << (*resolution)[0] << ' ' << (*resolution)[1];
    if (up != "y") os << " --up " << up;
    if (!maxMemory.empty()) os << " --max-memory " << maxMemory;
    if (levelSetAsFog) os << " --levelset-as-fog";
    if (!ocio.empty()) os << " --ocio " << ocio;
    if (!renderingSpace.empty()) os << " --rendering-space '" << renderingSpace << "'";
    if (!outputColorspace.empty()) os << " --output-colorspace '" << outputColorspace << "'";
    if (!display.empty()) os << " --display '" << display << "'";
    if (!view.empty()) os << " --view '" << view << "'";
    if (half) os << " --half";
    if (compression != "zip") os << " --compression " << compression;
    return os.str();
}

// ---------------------------------------------------------------------------------------------
// Options several sub-commands share
// ---------------------------------------------------------------------------------------------

void addThreadsOption(CLI::App &cmd, std::optional<int> &threads) {
    cmd.add_option("--threads", threads, "Worker threads, 0 = all available [0]");
}

void addVerbosityFlags(CLI::App &cmd, bool &verbose, bool &quiet, const std::string &quietHelp) {
    cmd.add_flag("-v,--verbose", verbose, "Say what is read and done");
    cmd.add_flag("-q,--quiet", quiet, quietHelp);
}

void applyVerbosity(bool verbose, bool quiet) {
    logLevel() = quiet ? LogLevel::Quiet : verbose ? LogLevel::Verbose : LogLevel::Normal;
    progressEnabled() = !quiet;
}

void applyMaxMemory(uint64_t bytes) {
    setMemoryLimit(bytes);
    if (!bytes) return;
    VdbReadPolicy policy = vdbReadPolicy();
    policy.memoryBytes = bytes;
    policy.memoryIsBudget = true;  // a read over it is out of memory (exit 6), not a corrupt file
    setVdbReadPolicy(policy);
}

std::string checkThreads(const std::string &command, const std::optional<int> &threads) {
    if (threads && *threads < 0) return command + ": --threads must be >= 0 (0 = all)";
    return "";
}

std::string checkIntegrator(const std::string &command, const std::optional<std::string> &integrator) {
    if (integrator && *integrator != "photon" && *integrator != "path" && *integrator != "single")
        return command + ": --integrator must be 'photon', 'path' or 'single', not '" + *integrator + "'";
    return "";
}

std::string checkResolution(const std::string &command, const std::optional<std::vector<int>> &resolution,
                            int maxSide) {
    if (resolution && (resolution->size() != 2 || (*resolution)[0] < 1 || (*resolution)[1] < 1 ||
                       (*resolution)[0] > maxSide || (*resolution)[1] > maxSide))
        return command + ": --resolution takes two integers W H in 1.." + std::to_string(maxSide);
    return "";
}

}  // namespace vdbp
