// vdb_photon — the comparison report (see report.h).
#include "compare/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <ostream>

#include "core/error.h"

namespace vdbp {

namespace {

using Opt = std::optional<double>;

std::string num(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}
std::string num(const Opt &v) {
    return v ? num(*v) : "-";
}

/// CSV cells keep more digits (voxel counts, masses to compare across frames).
std::string csvNum(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
}

std::string vec(const Vec3d3 &v) {
    return "(" + num(v[0]) + ", " + num(v[1]) + ", " + num(v[2]) + ")";
}

std::string sizeText(const Vec3d3 &v) {
    return v[0] == v[1] && v[1] == v[2] ? num(v[0]) : vec(v);
}

std::string frameLabel(const FrameComparison &f) {
    return f.frame ? "frame " + std::to_string(*f.frame) : "files";
}

/// Prints rows of cells with each column padded to its widest cell.
void printColumns(const std::vector<std::vector<std::string>> &rows, std::ostream &out,
                  const std::string &indent) {
    std::vector<size_t> width;
    for (const auto &row : rows) {
        width.resize(std::max(width.size(), row.size()), 0);
        for (size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
    }
    for (const auto &row : rows) {
        std::string line = indent;
        for (size_t c = 0; c < row.size(); ++c) {
            line += row[c];
            if (c + 1 < row.size()) line += std::string(width[c] - row[c].size() + 2, ' ');
        }
        while (!line.empty() && line.back() == ' ') line.pop_back();
        out << line << '\n';
    }
}

Opt ratio(const Opt &b, const Opt &a) {
    if (!a || !b || *a == 0) return std::nullopt;
    return *b / *a;
}

/// A metric by name from a frame (std::nullopt when absent or unknown).
Opt findMetric(const std::vector<Metric> &metrics, const std::string &name) {
    for (const Metric &m : metrics)
        if (m.first == name) return m.second;
    return std::nullopt;
}

std::vector<Metric> gridMetrics(const GridComparison &g) {
    const GridStats &a = g.a, &b = g.b;
    const auto count = [](const GridStats &s) -> Opt {
        return s.present ? Opt(double(s.activeVoxels)) : std::nullopt;
    };
    std::vector<Metric> m = {
        {"active_a", count(a)}, {"active_b", count(b)}, {"min_a", a.min}, {"max_a", a.max},
        {"mean_a", a.mean},     {"min_b", b.min},       {"max_b", b.max}, {"mean_b", b.mean},
        {"mass_a", a.mass},     {"mass_b", b.mass},
    };
    Opt delta, change;
    if (a.mass && b.mass) delta = *b.mass - *a.mass;
    if (delta && *a.mass != 0) change = std::abs(*delta) / std::abs(*a.mass);
    m.push_back({"mass_delta", delta});
    m.push_back({"mass_ratio", ratio(b.mass, a.mass)});
    m.push_back({"mass_change", change});
    const GridDiff &d = g.diff;
    const auto diffValue = [&](double v) { return d.compared ? Opt(v) : std::nullopt; };
    m.push_back({"union_voxels", diffValue(double(d.unionVoxels))});
    m.push_back({"differing_voxels", diffValue(double(d.differingVoxels))});
    m.push_back({"l1", diffValue(d.l1)});
    m.push_back({"rms", diffValue(d.rms)});
    m.push_back({"max_abs", diffValue(d.maxAbs)});
    return m;
}

std::vector<Metric> imageMetrics(const ImageMetrics &im) {
    return {{"relmse", im.relMse},
            {"mse", im.mse},
            {"psnr", im.psnr},
            {"max_abs", im.maxAbs},
            {"over_threshold", im.overThreshold}};
}

// ---------------------------------------------------------------------------------------------
// JSON
// ---------------------------------------------------------------------------------------------

using ojson = nlohmann::ordered_json;

ojson optJson(const Opt &v) {
    return v ? ojson(*v) : ojson(nullptr);
}

ojson statsJson(const GridStats &s) {
    ojson j;
    j["present"] = s.present;
    if (!s.present) return j;
    j["type"] = s.type;
    j["class"] = s.gridClass;
    j["saved_as_half"] = s.savedAsHalf;
    j["voxel_size"] = s.voxelSize;
    j["voxel_volume"] = s.voxelVolume;
    j["index_to_world"] = s.indexToWorld ? ojson(*s.indexToWorld) : ojson(nullptr);
    j["active_voxels"] = s.activeVoxels;
    j["non_finite_values"] = s.nonFinite;
    if (s.activeVoxels > 0) {
        j["index_bbox"] = {s.indexMin, s.indexMax};
        j["world_bbox"] = {s.worldMin, s.worldMax};
    } else {
        j["index_bbox"] = j["world_bbox"] = nullptr;
    }
    j["min"] = optJson(s.min);
    j["max"] = optJson(s.max);
    j["mean"] = optJson(s.mean);
    j["sum"] = optJson(s.sum);
    j["mass"] = optJson(s.mass);
    return j;
}

ojson gridJson(const GridComparison &g) {
    ojson j;
    j["a"] = statsJson(g.a);
    j["b"] = statsJson(g.b);
    j["transforms_match"] = g.transformsMatch;
    ojson d;
    d["compared"] = g.diff.compared;
    d["resampled"] = g.diff.resampled;
    d["non_finite_voxels"] = g.diff.nonFiniteVoxels;
    for (const Metric &m : gridMetrics(g)) d[m.first] = optJson(m.second);
    d["max_at_world"] = g.diff.maxAt ? ojson(*g.diff.maxAt) : ojson(nullptr);
    d["max_at_index"] = g.diff.maxAtIndex ? ojson(*g.diff.maxAtIndex) : ojson(nullptr);
    d["a_at_max"] = g.diff.maxAt ? ojson(g.diff.maxValueA) : ojson(nullptr);
    d["b_at_max"] = g.diff.maxAt ? ojson(g.diff.maxValueB) : ojson(nullptr);
    j["diff"] = d;
    j["notes"] = g.notes;
    return j;
}

ojson filesJson(const std::vector<std::pair<std::string, std::string>> &files) {
    ojson j = ojson::object();
    for (const auto &f : files) j[f.first] = f.second;
    return j;
}

// ---------------------------------------------------------------------------------------------
// The table
// ---------------------------------------------------------------------------------------------

void printFrame(const FrameComparison &f, std::ostream &out) {
    out << frameLabel(f) << "\n  A " << f.fileA << "\n  B " << f.fileB << "\n\n";

    // Step 1: the statistics of each grid in A and B.
    std::vector<std::vector<std::string>> rows = {{"grid", "", "type", "class", "voxel", "active",
                                                   "min", "max", "mean", "mass", "world bbox"}};
    for (const GridComparison &g : f.grids) {
        for (const auto *side : {&g.a, &g.b}) {
            const GridStats &s = *side;
            const std::string label = side == &g.a ? "A" : "B";
            const std::string name = side == &g.a ? (g.name.empty() ? "''" : g.name) : "";
            if (!s.present) {
                rows.push_back({name, label, "(missing)"});
                continue;
            }
            rows.push_back({name, label, s.type + (s.savedAsHalf ? " (half)" : ""), s.gridClass,
                            sizeText(s.voxelSize), std::to_string(s.activeVoxels), num(s.min),
                            num(s.max), num(s.mean), num(s.mass),
                            s.activeVoxels ? vec(s.worldMin) + " .. " + vec(s.worldMax) : "empty"});
        }
    }
    printColumns(rows, out, "  ");
    out << '\n';

    // Step 2: the differences B − A.
    rows = {{"grid", "union voxels", "differing", "L1", "RMS", "max |B-A|", "at (world)", "A there",
             "B there", "mass B/A"}};
    for (const GridComparison &g : f.grids) {
        const GridDiff &d = g.diff;
        if (!d.compared) {
            rows.push_back({g.name.empty() ? "''" : g.name, "not compared"});
            continue;
        }
        rows.push_back({g.name.empty() ? "''" : g.name, std::to_string(d.unionVoxels),
                        std::to_string(d.differingVoxels), num(d.l1), num(d.rms), num(d.maxAbs),
                        d.maxAt ? vec(*d.maxAt) : "-", d.maxAt ? num(d.maxValueA) : "-",
                        d.maxAt ? num(d.maxValueB) : "-", num(ratio(g.b.mass, g.a.mass))});
    }
    printColumns(rows, out, "  ");

    // Step 3: notes and the renders.
    bool first = true;
    for (const GridComparison &g : f.grids)
        for (const std::string &n : g.notes) {
            if (first) out << "  notes:\n", first = false;
            out << "    " << (g.name.empty() ? "''" : g.name) << ": " << n << '\n';
        }
    if (f.image) {
        const ImageMetrics &im = *f.image;
        out << "\n  render (B against A, " << im.width << "x" << im.height << "): relMSE "
            << num(im.relMse) << ", PSNR " << (im.psnr ? num(*im.psnr) + " dB" : "inf (identical)")
            << ", max |B-A| " << num(im.maxAbs) << ", pixels over " << num(im.threshold * 100)
            << "%: " << num(im.overThreshold * 100) << "%\n"
            << "  heatmap: blue = B darker, white = equal, red = B brighter; ends at +-"
            << num(im.heatmapScale) << " (mean RGB)\n";
        for (const auto &file : im.files)
            out << "    " << file.first << ": " << file.second << '\n';
    }
    out << '\n';
}

/// For sequences: the worst frame of the headline metrics of each grid and the render.
void printSummary(const CompareReport &r, std::ostream &out) {
    std::vector<std::string> names;
    for (const FrameComparison &f : r.frames) {
        for (const GridComparison &g : f.grids)
            for (const char *m : {"rms", "max_abs", "mass_change"}) {
                const std::string n = g.name + "." + m;
                if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
            }
        if (f.image)
            for (const char *m : {"image.relmse", "image.over_threshold"})
                if (std::find(names.begin(), names.end(), m) == names.end()) names.push_back(m);
    }
    std::vector<std::vector<std::string>> rows = {{"metric", "worst", "frame", "mean over frames"}};
    for (const std::string &n : names) {
        Opt worst, sum;
        int worstFrame = 0, count = 0;
        for (const FrameComparison &f : r.frames) {
            const Opt v = findMetric(frameMetrics(f), n);
            if (!v) continue;
            if (!worst || *v > *worst) worst = v, worstFrame = f.frame.value_or(0);
            sum = sum.value_or(0) + *v, ++count;
        }
        if (worst) rows.push_back({n, num(worst), std::to_string(worstFrame), num(*sum / count)});
    }
    out << "summary over " << r.frames.size() << " frames\n";
    printColumns(rows, out, "  ");
    out << '\n';
}

std::string gateText(const Gate &g) {
    std::string s = g.metric + " > " + num(g.limit) + ": ";
    if (!g.worst) return s + "EXCEEDED (never measured: no frame has this metric)";
    s += g.exceeded ? "EXCEEDED (" : "ok (worst ";
    s += num(*g.worst) + (g.worstFrame ? " at frame " + std::to_string(*g.worstFrame) : "") + ")";
    return s;
}

std::string csvCell(const std::string &s) {
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
}

}  // namespace

const std::vector<std::string> &gridMetricNames() {
    static const std::vector<std::string> names = [] {
        std::vector<std::string> n;
        for (const Metric &m : gridMetrics(GridComparison{})) n.push_back(m.first);
        return n;
    }();
    return names;
}

const std::vector<std::string> &imageMetricNames() {
    static const std::vector<std::string> names = [] {
        std::vector<std::string> n;
        for (const Metric &m : imageMetrics(ImageMetrics{})) n.push_back(m.first);
        return n;
    }();
    return names;
}

std::vector<Metric> frameMetrics(const FrameComparison &frame) {
    std::vector<Metric> all;
    for (const GridComparison &g : frame.grids)
        for (Metric &m : gridMetrics(g)) all.push_back({g.name + "." + m.first, m.second});
    if (frame.image)
        for (Metric &m : imageMetrics(*frame.image)) all.push_back({"image." + m.first, m.second});
    return all;
}

Gate parseGate(const std::string &arg) {
    const auto bad = [&](const std::string &why) {
        return Error(kExitUsage, "--fail-above " + arg + ": " + why);
    };
    const size_t eq = arg.find('=');
    if (eq == std::string::npos) throw bad("expected METRIC=VALUE (e.g. density.rms=0.01)");
    Gate g;
    g.metric = arg.substr(0, eq);
    const std::string value = arg.substr(eq + 1);
    char *end = nullptr;
    g.limit = std::strtod(value.c_str(), &end);
    if (value.empty() || *end != '\0' || !std::isfinite(g.limit))
        throw bad("'" + value + "' is not a number");
    const size_t dot = g.metric.rfind('.');
    if (dot == std::string::npos || dot == 0 || dot + 1 == g.metric.size())
        throw bad("the metric is GRID.NAME or image.NAME (e.g. density.rms, image.relmse)");
    const std::string subject = g.metric.substr(0, dot), name = g.metric.substr(dot + 1);
    const std::vector<std::string> &known =
        subject == "image" ? imageMetricNames() : gridMetricNames();
    if (std::find(known.begin(), known.end(), name) == known.end()) {
        std::string list;
        for (const std::string &k : known) list += (list.empty() ? "" : ", ") + k;
        throw bad("unknown metric '" + name + "' for " +
                  (subject == "image" ? "the render" : "a grid") + " (" + list + ")");
    }
    return g;
}

bool evaluateGates(CompareReport &report) {
    bool any = false;
    for (Gate &g : report.gates) {
        g.worst.reset(), g.worstFrame.reset();
        for (const FrameComparison &f : report.frames) {
            const Opt v = findMetric(frameMetrics(f), g.metric);
            if (v && (!g.worst || *v > *g.worst)) g.worst = v, g.worstFrame = f.frame;
        }
        g.exceeded = !g.worst || *g.worst > g.limit;
        any = any || g.exceeded;
    }
    return any;
}

void printTable(const CompareReport &r, std::ostream &out) {
    out << "vdb_photon compare\n  A " << r.a << "\n  B " << r.b << '\n';
    if (r.frames.size() > 1 || (!r.frames.empty() && r.frames[0].frame)) {
        std::string list;
        for (const FrameComparison &f : r.frames)
            list += (list.empty() ? "" : ", ") + std::to_string(f.frame.value_or(0));
        out << "  frames " << list << " (" << r.frames.size() << ")\n";
    }
    for (const std::string &n : r.notes) out << "  note: " << n << '\n';
    out << '\n';
    for (const FrameComparison &f : r.frames) printFrame(f, out);
    if (r.frames.size() > 1) printSummary(r, out);
    if (!r.files.empty()) {
        out << "report files\n";
        for (const auto &f : r.files) out << "  " << f.first << ": " << f.second << '\n';
        out << '\n';
    }
    if (!r.gates.empty()) {
        out << "fail-above\n";
        for (const Gate &g : r.gates) out << "  " << gateText(g) << '\n';
    }
}

void printJson(const CompareReport &r, std::ostream &out) {
    ojson j;
    j["a"] = r.a;
    j["b"] = r.b;
    j["notes"] = r.notes;
    j["frames"] = ojson::array();
    for (const FrameComparison &f : r.frames) {
        ojson fj;
        fj["frame"] = f.frame ? ojson(*f.frame) : ojson(nullptr);
        fj["file_a"] = f.fileA;
        fj["file_b"] = f.fileB;
        fj["grids"] = ojson::object();
        for (const GridComparison &g : f.grids) fj["grids"][g.name] = gridJson(g);
        if (f.image) {
            ojson ij;
            ij["width"] = f.image->width;
            ij["height"] = f.image->height;
            for (const Metric &m : imageMetrics(*f.image)) ij[m.first] = optJson(m.second);
            ij["threshold"] = f.image->threshold;
            ij["heatmap_scale"] = f.image->heatmapScale;
            ij["files"] = filesJson(f.image->files);
            fj["image"] = ij;
        } else {
            fj["image"] = nullptr;
        }
        j["frames"].push_back(fj);
    }
    j["files"] = filesJson(r.files);
    j["gates"] = ojson::array();
    bool failed = false;
    for (const Gate &g : r.gates) {
        j["gates"].push_back({{"metric", g.metric},
                              {"limit", g.limit},
                              {"worst", optJson(g.worst)},
                              {"worst_frame", g.worstFrame ? ojson(*g.worstFrame) : ojson(nullptr)},
                              {"exceeded", g.exceeded}});
        failed = failed || g.exceeded;
    }
    j["failed"] = failed;
    out << j.dump(2) << '\n';
}

void printCsv(const CompareReport &r, std::ostream &out) {
    std::vector<std::string> columns;
    std::vector<std::vector<Metric>> perFrame;
    for (const FrameComparison &f : r.frames) {
        perFrame.push_back(frameMetrics(f));
        for (const Metric &m : perFrame.back())
            if (std::find(columns.begin(), columns.end(), m.first) == columns.end())
                columns.push_back(m.first);
    }
    out << "frame,file_a,file_b";
    for (const std::string &c : columns) out << ',' << csvCell(c);
    out << '\n';
    for (size_t i = 0; i < r.frames.size(); ++i) {
        const FrameComparison &f = r.frames[i];
        out << (f.frame ? std::to_string(*f.frame) : "") << ',' << csvCell(f.fileA) << ','
            << csvCell(f.fileB);
        for (const std::string &c : columns) {
            const Opt v = findMetric(perFrame[i], c);
            out << ',' << (v ? csvNum(*v) : "");
        }
        out << '\n';
    }
}

}  // namespace vdbp
