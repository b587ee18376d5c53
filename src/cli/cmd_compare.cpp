// vdb_photon compare A B: per frame, the statistics and differences of the grids of two caches
// (src/compare/); with --scene, two matched renders and their image metrics; a report folder
// with JSON, CSV, images and plots over frames; --fail-above gates for CI. docs/compare.md.
#include "cli/cmd_compare.h"

#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "cli/commands.h"
#include "color/color_manager.h"
#include "compare/frame_compare.h"
#include "compare/image_metrics.h"
#include "compare/report.h"
#include "compare/sequence.h"
#include "core/cancel.h"
#include "core/error.h"
#include "core/frame_range.h"
#include "core/log.h"
#include "core/memory.h"
#include "io/exr_reader.h"
#include "io/exr_writer.h"
#include "io/png_writer.h"
#include "io/vdb_reader.h"
#include "scene/scene_loader.h"

namespace vdbp {

namespace fs = std::filesystem;

std::string CompareOptions::validate() const {
    if (a.empty() || b.empty()) return "compare: needs two caches, A and B";
    if (json && csv) return "compare: --json and --csv both print to stdout; choose one";
    if (!scene.empty() && outDir.empty())
        return "compare: --scene writes renders and images: give a report folder with -o DIR";
    if (!(pixelThreshold > 0)) return "compare: --pixel-threshold must be > 0";
    if (spp && (*spp < 1 || *spp > 1000000)) return "compare: --spp must be in 1..1000000";
    if (photons && (*photons < 0 || *photons > 4000000000LL))
        return "compare: --photons must be in 0..4e9";
    if (std::string err = checkThreads("compare", threads); !err.empty()) return err;
    if (std::string err = checkIntegrator("compare", integrator); !err.empty()) return err;
    if (std::string err = checkResolution("compare", resolution, 65536); !err.empty()) return err;
    if (scene.empty() && (spp || photons || seed || integrator || resolution || !sets.empty()))
        return "compare: --spp, --photons, --seed, --integrator, --resolution and --set need "
               "--scene";
    if (!maxMemory.empty() && !parseByteSize(maxMemory))
        return "compare: --max-memory " + maxMemory + ": not a size (bytes, or 8G, 512M, ...)";
    return "";
}

void addCompareOptions(CLI::App &cmd, CompareOptions &o) {
    cmd.add_option(
           "a", o.a,
           "Cache A, the reference: a .vdb file or a frame pattern (fluid_####.vdb, %04d, $F4)")
        ->required();
    cmd.add_option("b", o.b, "Cache B, measured against A: a .vdb file or a frame pattern")
        ->required();
    cmd.add_option("--frames", o.frames,
                   "Frames, OpenCue syntax: 1-100, 1-100x2, 1,5,10-20 [the frames both patterns "
                   "have on disk]");
    cmd.add_option("--grids", o.grids,
                   "Grids to compare, e.g. density,temperature [every grid of A and B]")
        ->delimiter(',');
    cmd.add_option(
        "--scene", o.scene,
        "Scene file: render A and B with it (every volume reads the cache) and compare the images");
    cmd.add_option(
        "-o,--output", o.outDir,
        "Report folder: report.txt, report.json, frames.csv, plots, renders and difference images");
    cmd.add_flag("--json", o.json, "Print the report as one JSON document instead of the table");
    cmd.add_flag("--csv", o.csv, "Print the per-frame metrics as CSV instead of the table");
    cmd.add_option("--fail-above", o.failAbove,
                   "METRIC=VALUE: exit 7 when the metric exceeds VALUE in any frame, e.g. "
                   "density.rms=0.01, density.mass_change=0.05, image.relmse=0.02 (repeatable)");
    cmd.add_flag("--no-plots", o.noPlots, "Do not draw the plots over frames (python3-matplotlib)");
    cmd.add_option("--pixel-threshold", o.pixelThreshold,
                   "Relative error |B-A|/sqrt(A^2+0.01) that makes a pixel count as over")
        ->capture_default_str();
    cmd.add_option("--spp", o.spp, "--scene: camera samples per pixel [scene]");
    cmd.add_option("--photons", o.photons, "--scene: photons stored in pass 1 [scene]");
    cmd.add_option("--seed", o.seed, "--scene: random seed, the same for A and B [scene, else 0]");
    cmd.add_option("--integrator", o.integrator,
                   "--scene: photon, path or single [scene, else photon]");
    cmd.add_option("--resolution", o.resolution, "--scene: image size W H [scene]")->expected(2);
    cmd.add_option("--set", o.sets, "--scene: override a scene value, key.path=JSON (repeatable)");
    addThreadsOption(cmd, o.threads);
    cmd.add_option("--max-memory", o.maxMemory,
                   "Memory budget for the reads and renders, e.g. 8G [the machine's memory]");
    addVerbosityFlags(cmd, o.verbose, o.quiet, "No progress, errors only");
}

namespace {

// ---------------------------------------------------------------------------------------------
// Frames and files
// ---------------------------------------------------------------------------------------------

struct FramePlan {
    std::vector<std::optional<int>> frames;  ///< one entry without a number for two plain files
    std::vector<std::string> notes;
};

std::string listFrames(const std::vector<int> &frames) {
    std::string s;
    for (int f : frames) s += (s.empty() ? "" : ", ") + std::to_string(f);
    return s;
}

/// The frames to compare: --frames, else those both patterns have on disk.
FramePlan planFrames(const CompareOptions &o) {
    const bool patA = isFramePattern(o.a), patB = isFramePattern(o.b);
    FramePlan plan;
    if (!o.frames.empty()) {
        if (!patA && !patB)
            throw Error(kExitUsage,
                        "compare: --frames needs a frame pattern in A or B (####, %04d, $F4)");
        for (int f : parseFrameRange(o.frames)) plan.frames.push_back(f);
        // Every file asked for must exist before any work.
        for (const auto &f : plan.frames)
            for (const std::string *p : {&o.a, &o.b}) {
                const std::string file = substituteFrame(*p, *f);
                if (!fs::exists(file))
                    throw inputError(
                        file, "no such file (frame " + std::to_string(*f) + " of " + *p + ")");
            }
        return plan;
    }
    if (!patA && !patB) {
        plan.frames.push_back(std::nullopt);
        return plan;
    }
    const std::vector<int> inA = patA ? framesOnDisk(o.a) : std::vector<int>{};
    const std::vector<int> inB = patB ? framesOnDisk(o.b) : std::vector<int>{};
    std::vector<int> both, onlyA, onlyB;
    if (patA && patB) {
        std::set_intersection(inA.begin(), inA.end(), inB.begin(), inB.end(),
                              std::back_inserter(both));
        std::set_difference(inA.begin(), inA.end(), inB.begin(), inB.end(),
                            std::back_inserter(onlyA));
        std::set_difference(inB.begin(), inB.end(), inA.begin(), inA.end(),
                            std::back_inserter(onlyB));
    } else {
        both = patA ? inA : inB;
    }
    if (both.empty())
        throw inputError(patA ? o.a : o.b,
                         patA && patB ? "A and B have no frame in common on disk (A: " +
                                            (inA.empty() ? "none" : listFrames(inA)) +
                                            "; B: " + (inB.empty() ? "none" : listFrames(inB)) + ")"
                                      : "no file matches the frame pattern");
    if (!onlyA.empty())
        plan.notes.push_back("frames only in A, not compared: " + listFrames(onlyA));
    if (!onlyB.empty())
        plan.notes.push_back("frames only in B, not compared: " + listFrames(onlyB));
    for (int f : both) plan.frames.push_back(f);
    return plan;
}

std::string fileFor(const std::string &pattern, const std::optional<int> &frame) {
    return frame ? substituteFrame(pattern, *frame) : pattern;
}

/// ".0040" for frame 40, "" for two plain files.
std::string frameTag(const std::optional<int> &frame) {
    if (!frame) return "";
    char buf[24];
    std::snprintf(buf, sizeof buf, ".%04d", *frame);
    return buf;
}

// ---------------------------------------------------------------------------------------------
// Output files
// ---------------------------------------------------------------------------------------------

/// Writes @p text to @p path through a temporary file and a rename (never a partial file).
void writeTextFile(const std::string &path, const std::string &text) {
    AtomicOutputFile file(path);
    {
        std::ofstream out(file.tempPath(), std::ios::binary);
        out << text;
        out.flush();
        if (!out) throw Error(kExitOutputFailure, path + ": cannot write");
    }
    file.commit();
}

void writeRgb8(const std::string &path, const Rgb8Image &img) {
    writePng(path, img.width, img.height, img.rgb, /*tagSrgb=*/true);
}

/// The folder of this executable's shared files (as color_manager.cpp finds the OCIO config).
std::string plotScript() {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (ec) return "";
    for (const fs::path &p : {exe.parent_path() / "share/vdb_photon/compare_plots.py",
                              exe.parent_path() / "../share/vdb_photon/compare_plots.py"})
        if (fs::exists(p, ec)) return p.string();
    return "";
}

std::string shellQuote(const std::string &s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

/// Draws the plots over frames from the CSV with tools/compare_plots.py (python3-matplotlib);
/// what it wrote goes into the report's files, what went wrong into its notes.
void drawPlots(const std::string &csv, const std::string &dir, CompareReport &report) {
    const std::string script = plotScript();
    if (script.empty()) {
        report.notes.push_back(
            "plots skipped: compare_plots.py not found beside the executable (share/vdb_photon/)");
        return;
    }
    // Debian's interpreter first: python3-matplotlib is installed for it, and a python3 found
    // first on PATH (pyenv, a virtualenv) may not have it.
    const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    const std::string cmd =
        python + " " + shellQuote(script) + " " + shellQuote(csv) + " " + shellQuote(dir) + " 2>&1";
    verbose("plots: ", cmd);
    FILE *pipe = ::popen(cmd.c_str(), "r");
    if (!pipe) {
        report.notes.push_back("plots skipped: cannot run python3");
        return;
    }
    std::string out;
    char buf[512];
    while (std::fgets(buf, sizeof buf, pipe)) out += buf;
    const int status = ::pclose(pipe);
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::istringstream lines(out);
    std::string line, firstOther;
    while (std::getline(lines, line)) {
        if (line.rfind("wrote ", 0) == 0) {
            const std::string path = line.substr(6);
            report.files.push_back({"plot " + fs::path(path).stem().string(), path});
        } else if (firstOther.empty() && !line.empty()) {
            firstOther = line;
        }
    }
    if (code == 127)
        report.notes.push_back(
            "plots skipped: python3 is not installed (frames.csv has the numbers)");
    else if (code != 0)
        report.notes.push_back("plots skipped: " +
                               (firstOther.empty()
                                    ? "compare_plots.py failed (exit " + std::to_string(code) + ")"
                                    : firstOther));
}

// ---------------------------------------------------------------------------------------------
// Matched renders (--scene)
// ---------------------------------------------------------------------------------------------

struct SceneSetup {
    size_t volumes = 0;
    ColorManager color;
    std::string renderingSpace, display, view;
};

SceneSetup prepareScene(const CompareOptions &o, const std::optional<int> &firstFrame) {
    const SceneDesc desc = loadSceneFile(o.scene, firstFrame.value_or(1), o.sets);
    if (desc.volumes.empty())
        throw inputError(o.scene, "volumes: the scene has no volume to read A and B into");
    SceneSetup s{desc.volumes.size(), ColorManager::load("", ""), "", "", ""};
    s.renderingSpace = s.color.requireRenderingSpace(desc.color.renderingSpace,
                                                     o.scene + ": color.rendering_space");
    s.display = s.color.defaultDisplay();
    s.view = s.color.defaultView(s.display);
    return s;
}

/// Renders @p file with the scene (every volume reading it) to @p exr and @p png.
void renderWith(const CompareOptions &o, const SceneSetup &s, const std::optional<int> &frame,
                const std::string &file, const std::string &exr, const std::string &png) {
    RenderOptions r;
    r.input = o.scene;
    r.output = exr;
    r.preview = png;
    r.frame = frame.value_or(1);
    r.sets = o.sets;
    const std::string path = nlohmann::json(fs::absolute(file).lexically_normal().string()).dump();
    for (size_t i = 0; i < s.volumes; ++i)
        r.sets.push_back("volumes." + std::to_string(i) + ".file=" + path);
    r.photons = o.photons, r.spp = o.spp, r.threads = o.threads, r.seed = o.seed;
    r.integrator = o.integrator;
    r.resolution = o.resolution;
    r.maxMemory = o.maxMemory;
    r.verbose = o.verbose, r.quiet = o.quiet;
    info("compare: rendering ", file);
    runRender(r);
}

ImageMetrics renderPair(const CompareOptions &o, const SceneSetup &s, const FrameComparison &fc) {
    const std::string tag = frameTag(fc.frame);
    const auto out = [&](const std::string &name) {
        return (fs::path(o.outDir) / (name + tag)).string();
    };
    const std::string exrA = out("a") + ".exr", exrB = out("b") + ".exr";
    const std::string pngA = out("a") + ".png", pngB = out("b") + ".png";
    renderWith(o, s, fc.frame, fc.fileA, exrA, pngA);
    throwIfCancelled();
    renderWith(o, s, fc.frame, fc.fileB, exrB, pngB);
    throwIfCancelled();

    // The metrics on the pixels as written (the rendering space), then the difference images.
    const Image a = readExrRgba(exrA), b = readExrRgba(exrB);
    ImageMetrics m = measureImages(a, b, o.pixelThreshold);
    const Image diff = signedDifference(a, b);
    m.heatmapScale = heatmapScale(diff);
    ExrWriteOptions w;
    w.metadata = {
        {"vdbp/compare", "B - A"}, {"vdbp/compare_a", fc.fileA}, {"vdbp/compare_b", fc.fileB}};
    const std::string exrDiff = out("diff") + ".exr", pngHeat = out("heatmap") + ".png",
                      pngSide = out("side_by_side") + ".png";
    writeExr(exrDiff, diff, w);
    writeRgb8(pngHeat, differenceHeatmap(diff, m.heatmapScale));
    const auto display = [&](const Image &img) {
        return Rgb8Image{img.width, img.height,
                         s.color.toDisplay8(img, s.renderingSpace, s.display, s.view)};
    };
    writeRgb8(pngSide, sideBySide(display(a), display(b)));
    m.files = {{"a", exrA},
               {"b", exrB},
               {"a_png", pngA},
               {"b_png", pngB},
               {"difference", exrDiff},
               {"heatmap", pngHeat},
               {"side_by_side", pngSide}};
    return m;
}

}  // namespace

int runCompare(const CompareOptions &o) {
    applyVerbosity(o.verbose, o.quiet);
    if (const std::string err = o.validate(); !err.empty()) throw Error(kExitUsage, err);
    CompareReport report;
    report.a = o.a, report.b = o.b;
    for (const std::string &g : o.failAbove) report.gates.push_back(parseGate(g));
    installCancelHandlers();

    // The memory budget bounds the read sandbox too, as in render.
    applyMaxMemory(o.maxMemory.empty() ? 0 : parseByteSize(o.maxMemory).value_or(0));

    // Step 1: the frames, the report folder and the scene, all checked before any long work.
    const FramePlan plan = planFrames(o);
    report.notes = plan.notes;
    if (!o.outDir.empty()) {
        std::error_code ec;
        fs::create_directories(o.outDir, ec);
        if (ec)
            throw Error(kExitOutputFailure,
                        o.outDir + ": cannot create the report folder: " + ec.message());
        checkOutputPath((fs::path(o.outDir) / "report.json").string());
    }
    std::optional<SceneSetup> scene;
    if (!o.scene.empty()) scene = prepareScene(o, plan.frames.front());

    // Step 2: each frame.
    for (size_t i = 0; i < plan.frames.size(); ++i) {
        const std::optional<int> &frame = plan.frames[i];
        const std::string fa = fileFor(o.a, frame), fb = fileFor(o.b, frame);
        if (plan.frames.size() > 1)
            info("compare: frame ", *frame, " (", i + 1, "/", plan.frames.size(), ")");
        FrameComparison fc = compareFrame(fa, fb, o.grids, frame);
        throwIfCancelled();
        if (scene) fc.image = renderPair(o, *scene, fc);
        report.frames.push_back(std::move(fc));
    }
    const bool failed = evaluateGates(report);

    // Step 3: the report folder (the CSV first: the plots are drawn from it).
    if (!o.outDir.empty()) {
        const fs::path dir(o.outDir);
        std::ostringstream csv;
        printCsv(report, csv);
        writeTextFile((dir / "frames.csv").string(), csv.str());
        report.files.push_back({"csv", (dir / "frames.csv").string()});
        if (report.frames.size() > 1 && !o.noPlots)
            drawPlots((dir / "frames.csv").string(), o.outDir, report);
        report.files.push_back({"json", (dir / "report.json").string()});
        report.files.push_back({"table", (dir / "report.txt").string()});
        std::ostringstream json, table;
        printJson(report, json);
        printTable(report, table);
        writeTextFile((dir / "report.json").string(), json.str());
        writeTextFile((dir / "report.txt").string(), table.str());
    }
    for (const std::string &n : report.notes)
        if (n.rfind("plots skipped", 0) == 0) warn(n);

    // Step 4: stdout.
    if (o.json)
        printJson(report, std::cout);
    else if (o.csv)
        printCsv(report, std::cout);
    else
        printTable(report, std::cout);
    std::cout.flush();
    return failed ? kExitThresholdExceeded : kExitOk;
}

}  // namespace vdbp
