// vdb_photon — command-line front end. The one place that catches errors and sets the exit code.
#include "cli/cmd_compare.h"
#include "cli/commands.h"

#include "core/cancel.h"
#include "core/error.h"
#include "core/log.h"
#include "core/memory.h"
#include "io/read_sandbox.h"
#include "scene/scene_desc.h"

#include <CLI/CLI.hpp>

#include <iostream>
#include <new>

namespace {

const char *kExitCodes =
    "Exit codes: 0 success, 2 usage error, 3 bad input (file, grid, scene key), 4 render failure,\n"
    "5 output could not be written, 6 out of memory (over --max-memory or the machine's memory),\n"
    "7 compare: a --fail-above limit exceeded, 130/143 interrupted.";

void addRenderOptions(CLI::App &cmd, vdbp::RenderOptions &o) {
    const vdbp::RenderSettings defaults;
    cmd.add_option("input", o.input, "Scene file (.json) or a bare .vdb for a quick look")->required();
    cmd.add_option("-o,--output", o.output, "Output OpenEXR image")->required();
    cmd.add_option("--preview", o.preview, "Also write an 8-bit PNG preview through the display/view");
    cmd.add_option("--frame", o.frame, "Frame number substituted for ####, %04d, $F4 in file names")->capture_default_str();
    cmd.add_option("--frames", o.frames,
                   "Frames to render in this process, OpenCue syntax: 1-100, 1-100x2, 1,5,10-20 "
                   "(docs/farm.md); -o and --preview then need a frame pattern");
    cmd.add_flag("--skip-existing", o.skipExisting, "Leave frames whose output already exists alone");
    cmd.add_option("--missing-frames", o.missingFrames,
                   "A frame whose .vdb file is missing: error (exit 3, naming the frame) or skip (a warning)")
        ->capture_default_str();
    cmd.add_option("--crop", o.crop,
                   "Render only pixels x0,y0,x1,y1 (top-left origin, x1 and y1 exclusive); the EXR's data "
                   "window is the crop, its display window the full image");
    cmd.add_option("--tile", o.tile,
                   "Render tile I of N (1 <= I <= N): band I of N equal bands of rows; "
                   "`vdb_photon merge` assembles them bit for bit");
    cmd.add_option("--photon-map", o.photonMap,
                   "Read pass 1 from a file written by `vdb_photon photons` (refused, exit 3, unless it was "
                   "made for this scene, lights, photon count and seed)");
    cmd.add_option("--photons", o.photons,
                   "Photons stored in pass 1 (the pass emits what it takes) [scene, else " +
                       std::to_string(defaults.photons) + "]");
    cmd.add_option("--spp", o.spp, "Camera samples per pixel [scene, else " + std::to_string(defaults.spp) + "]");
    vdbp::addThreadsOption(cmd, o.threads);
    cmd.add_option("--seed", o.seed, "Random seed [scene, else 0]");
    cmd.add_option("--integrator", o.integrator, "photon (Jensen-Christensen), path (unbiased reference) or single (single scattering only, no photon pass: a quick preview) [photon]");
    cmd.add_option("--max-depth", o.maxDepth,
                   "Scattering events per path at most (render.max_bounces); --integrator path --max-depth 1 "
                   "is single scattering, the reference of --integrator single [scene, else 100000]");
    cmd.add_option("--set", o.sets, "Override a scene value: key.path=JSON, e.g. volumes.0.phase_g=0.5 (repeatable)");
    cmd.add_option("--aov", o.aovs, "Extra EXR layers: direct,indirect,emission,transmittance,background,depth")->delimiter(',');
    cmd.add_option("--resolution", o.resolution, "Image size W H (overrides the scene)")->expected(2);
    cmd.add_option("--up", o.up, "Quick look: up axis of the .vdb (y, or z for Blender caches; either case)")
        ->capture_default_str()
        ->transform(vdbp::lowerCase);
    cmd.add_option("--max-memory", o.maxMemory,
                   "Memory budget, e.g. 8G, 512M or bytes: image buffers and photon map beyond it are refused "
                   "(exit 6) before they are allocated [the machine's memory]");
    cmd.add_flag("--levelset-as-fog", o.levelSetAsFog,
                 "Render a level set given as density as a fog volume (0 outside, 1 inside)");
    cmd.add_option("--ocio", o.ocio, "OpenColorIO config [$OCIO, else the bundled config]");
    cmd.add_option("--rendering-space", o.renderingSpace,
                   "Scene-linear colour space of the scene's RGB values [scene color.rendering_space, else ACEScg]");
    cmd.add_option("--output-colorspace", o.outputColorspace, "Colour space of the EXR pixels [the rendering space]");
    cmd.add_option("--display", o.display, "Preview display [the config's default: sRGB]");
    cmd.add_option("--view", o.view, "Preview view [the display's default: ACES 1.0 - SDR Video]");
    cmd.add_flag("--half", o.half, "16-bit half channels instead of 32-bit float");
    cmd.add_option("--compression", o.compression, "EXR compression: zip, piz, dwaa, none")->capture_default_str();
    vdbp::addVerbosityFlags(cmd, o.verbose, o.quiet, "No progress or summary, errors only");
}

}  // namespace

int main(int argc, char **argv) {
    vdbp::stopIdleLibraryThreads();  // before any thread of ours: see read_sandbox.h
    CLI::App app{"vdb_photon: volume photon mapping (Jensen & Christensen 1998) for OpenVDB smoke and fire"};
    app.footer(kExitCodes);
    app.require_subcommand(0, 1);
    bool showVersion = false;
    app.add_flag("--version", showVersion, "Print the versions of vdb_photon and its libraries");

    vdbp::RenderOptions renderOpts;
    CLI::App *render = app.add_subcommand("render", "Render a scene file or a .vdb to OpenEXR");
    addRenderOptions(*render, renderOpts);
    render->footer(kExitCodes);

    std::string infoFile;
    CLI::App *info = app.add_subcommand("info", "List the grids of a .vdb file");
    info->add_option("file", infoFile, "OpenVDB file")->required();
    bool infoVerbose = false;
    info->add_flag("-v,--verbose", infoVerbose,
                   "Say how the file was read (the reader process, its time and peak memory)");
    info->footer(kExitCodes);

    vdbp::CompareOptions compareOpts;
    CLI::App *compare = app.add_subcommand("compare", "Compare two caches: grid statistics and differences per frame, matched renders");
    vdbp::addCompareOptions(*compare, compareOpts);
    compare->footer(kExitCodes);
    vdbp::RenderOptions photonsOpts;
    CLI::App *photons = vdbp::addPhotonsCommand(app, photonsOpts);
    photons->footer(kExitCodes);

    vdbp::MergeOptions mergeOpts;
    CLI::App *merge = app.add_subcommand("merge", "Assemble the tiles of one render (render --tile/--crop) into one EXR");
    merge->add_option("tiles", mergeOpts.tiles, "Tile EXRs")->required();
    merge->add_option("-o,--output", mergeOpts.output, "Output OpenEXR image")->required();
    merge->add_flag("-q,--quiet", mergeOpts.quiet, "Errors only");
    merge->footer(kExitCodes);

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp &e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp &e) {
        return app.exit(e);
    } catch (const CLI::ParseError &e) {
        std::cerr << "vdb_photon: " << e.what() << " (see --help)\n";
        return vdbp::kExitUsage;
    }

    try {
        if (showVersion) { std::cout << vdbp::versionText(); return vdbp::kExitOk; }
        if (*render) {
            vdbp::applyVerbosity(renderOpts.verbose, renderOpts.quiet);
            return vdbp::runRender(renderOpts);
        }
        if (*info) {
            vdbp::applyVerbosity(infoVerbose, false);
            return vdbp::runInfo(infoFile);
        }
        if (*compare) return vdbp::runCompare(compareOpts);
        if (*photons) {
            vdbp::applyVerbosity(photonsOpts.verbose, photonsOpts.quiet);
            return vdbp::runPhotons(photonsOpts);
        }
        if (*merge) {
            if (mergeOpts.quiet) vdbp::logLevel() = vdbp::LogLevel::Quiet;
            return vdbp::runMerge(mergeOpts);
        }
        std::cout << app.help();
        return vdbp::kExitUsage;
    } catch (const vdbp::Error &e) {
        // A signal can make other steps fail first (the VDB read child dies with the group).
        if (vdbp::cancelExitCode() && e.code() != vdbp::cancelExitCode()) {
            std::cerr << "vdb_photon: error: interrupted (" << e.what() << "); no output written\n";
            return vdbp::cancelExitCode();
        }
        std::cerr << "vdb_photon: error: " << e.what() << "\n";
        return e.code();
    } catch (const std::bad_alloc &) {
        std::cerr << vdbp::outOfMemoryMessage() << "\n";
        return vdbp::kExitOutOfMemory;
    } catch (const std::exception &e) {
        std::cerr << "vdb_photon: error: " << e.what() << "\n";
        return vdbp::kExitRenderFailure;
    }
}
