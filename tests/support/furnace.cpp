#include "support/furnace.h"

#include <algorithm>
#include <sstream>

namespace vdbp::test {

const std::string &furnaceCubeVdb() {
    static TempDir dir;
    static const std::string path = [] {
        const std::string p = dir.file("cube.vdb");
        writeVdb(p, {makeCubeGrid("density", kFurnaceN, kFurnaceVoxel, 1.0f)});
        return p;
    }();
    return path;
}

SceneDesc furnaceScene(double g, double tau, RenderSettings::Integrator integrator, double fovDeg,
                       int res) {
    SceneDesc d;
    d.camera = camera(Vec3(0.3, 0.2, 3), Vec3(0, 0, 0), fovDeg, res, res);
    d.volumes.push_back(volumeDesc(furnaceCubeVdb(), RGB(0.0),
                                   RGB(tau / cubeThickness(kFurnaceN, kFurnaceVoxel)), g));
    d.lights.push_back(environmentLight(RGB(1.0), /*visible=*/true));
    d.render.integrator = integrator;
    return d;
}

Image binPixels(const Image &img, int f) {
    Image out(img.width / f, img.height / f);
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x) {
            double sum[4] = {0, 0, 0, 0};
            for (int j = 0; j < f; ++j)
                for (int i = 0; i < f; ++i)
                    for (int c = 0; c < 4; ++c) sum[c] += img.pixel(x * f + i, y * f + j)[c];
            for (int c = 0; c < 4; ++c) out.pixel(x, y)[c] = float(sum[c] / (f * f));
        }
    return out;
}

std::string furnaceCaseName(double g, double tau) {
    auto fmt = [](double x) {
        std::ostringstream os;
        os << x;
        std::string s = os.str();
        std::replace(s.begin(), s.end(), '.', 'p');
        std::replace(s.begin(), s.end(), '-', 'm');
        std::replace(s.begin(), s.end(), '+', '_');
        return s;
    };
    return "g" + fmt(g) + "_tau" + fmt(tau);
}

}  // namespace vdbp::test
