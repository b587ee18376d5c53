// docs/scene-format.md against the loader: every key the loader knows is documented in its
// section, and every row of the `render` table is a key the loader knows. The keys come from the
// loader itself (parseScene's keysAsked: what it looked for), on a scene with one object of each
// kind: both emission modes, every light type, every surface and material type. A key added to
// the loader without its documentation, or a documented key the loader dropped, fails here.
#include "scene/scene_loader.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>

using namespace vdbp;

namespace {

const char *kEveryKind = R"({
  "camera": {},
  "color": {},
  "volumes": [
    {"file": "a.vdb", "emission": {"mode": "color", "grid": "flame"}},
    {"file": "b.vdb", "emission": {"mode": "blackbody", "grid": "temperature"}}
  ],
  "lights": [
    {"type": "directional"}, {"type": "point"}, {"type": "spot"}, {"type": "quad"},
    {"type": "environment"}
  ],
  "surfaces": [
    {"type": "sphere", "material": {"type": "diffuse"}},
    {"type": "quad", "material": {"type": "dielectric"}},
    {"type": "plane", "material": {"type": "mirror"}},
    {"type": "mesh", "file": "m.obj", "material": {"type": "occluder"}}
  ],
  "render": {}
})";

/// docs/scene-format.md split at its `## ` headings: heading text → the section's text.
std::map<std::string, std::string> docSections() {
    std::ifstream f(std::string(VDBP_SOURCE_DIR) + "/docs/scene-format.md");
    std::map<std::string, std::string> out;
    std::string line, current = "(top)";
    while (std::getline(f, line)) {
        if (line.rfind("## ", 0) == 0) current = line.substr(3);
        out[current] += line + "\n";
    }
    return out;
}

/// The section a loader object path belongs to: "volumes[1].emission" → "`volumes`".
std::string sectionOf(const std::string &objectPath) {
    if (objectPath.empty()) return "";
    const std::string head = objectPath.substr(0, objectPath.find_first_of("[."));
    return "`" + head + "`";
}

}  // namespace

TEST(DocumentedKeys, EveryKeyTheLoaderKnowsIsInItsSection) {
    std::map<std::string, std::vector<std::string>> asked;
    parseScene(nlohmann::json::parse(kEveryKind), "", "scene.json", 1, &asked);
    const std::map<std::string, std::string> docs = docSections();
    ASSERT_GT(docs.size(), 5u) << "docs/scene-format.md not found or without sections";
    std::string all;
    for (const auto &[name, text] : docs) all += text;
    size_t checked = 0;
    for (const auto &[path, keys] : asked) {
        const std::string section = sectionOf(path);
        const auto it = section.empty() ? docs.end() : docs.find(section);
        if (!section.empty()) {
            ASSERT_NE(it, docs.end()) << "no section " << section << " for " << path;
        }
        const std::string &text = section.empty() ? all : it->second;
        for (const std::string &key : keys) {
            EXPECT_NE(text.find("`" + key + "`"), std::string::npos)
                << "docs/scene-format.md, section " << (section.empty() ? "(any)" : section) << ": the loader reads "
                << (path.empty() ? key : path + "." + key) << ", which the section does not name";
            ++checked;
        }
    }
    EXPECT_GT(checked, 80u) << "the loader asked for fewer keys than a scene of every kind has";
}

TEST(DocumentedKeys, EveryRowOfTheRenderTableIsAKeyTheLoaderKnows) {
    std::map<std::string, std::vector<std::string>> asked;
    parseScene(nlohmann::json::parse(kEveryKind), "", "scene.json", 1, &asked);
    const std::set<std::string> known(asked["render"].begin(), asked["render"].end());
    const std::string render = docSections()["`render`"];
    ASSERT_FALSE(render.empty()) << "docs/scene-format.md has no ## `render` section";
    std::istringstream in(render);
    std::string line;
    const std::regex row(R"(^\| `([a-z_]+)` \|)");
    size_t rows = 0;
    while (std::getline(in, line)) {
        std::smatch m;
        if (!std::regex_search(line, m, row)) continue;
        ++rows;
        EXPECT_TRUE(known.count(m[1])) << "docs/scene-format.md documents render." << m[1]
                                       << ", which the loader does not read";
    }
    EXPECT_GE(rows, 20u) << "the render table's rows were not found";
}
