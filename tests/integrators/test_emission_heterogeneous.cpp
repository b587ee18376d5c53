// A heterogeneous emission-only ray: absorbing, emitting, non-scattering medium with smooth
// density and emission grids, and an oblique camera ray, against the emission integral
//     L = ∫ σ_a(x(t))·Le(x(t))·exp(−∫₀ᵗ σ_a) dt,   σ_a = sigma_a·ρ,  Le = color·scale·e
// computed here from the grids themselves with OpenVDB's trilinear BoxSampler (ρ, e looked up
// in index space through each grid's own transform), not by the renderer.
//
// Quadrature: the ray is cut where it crosses the voxel-cell planes (integer index coordinates),
// so inside each piece ρ and e are cubic polynomials in t (trilinear along a line). Each piece is
// split into m sub-intervals; the optical depth advances by 3-point Gauss–Legendre (exact for
// the cubic σ_a) and L by 5-point Gauss–Legendre with τ at each node from the same exact rule.
// m = 4 and m = 8 agree to 6e-9 relative (checked below to 1e-7: OpenVDB's sampler interpolates
// in float, so the lookups carry ~1e-7 rounding), so the reference is exact for all purposes here.
//
// Along the ray the density varies 0.2 … 1.18 and the red optical depth is 2.2.
// Tolerances: path tracer (emission at every tentative collision), 200000 samples: within 4
// standard errors, stderr < 0.5% of L. Photon ray marcher (one jittered σ_t and source sample per
// step, adaptive halving), 256 samples: 4 standard errors + 0.3% at the default step (1 voxel),
// + 0.05% at step 0.25 (its bias is second order in the step).
// Measured (Release): marcher at step 1: −0.17%, −0.12%, −0.09% (R, G, B; stderr 0.017%); at
// step 0.25: −0.020%, −0.0004%, +0.013% (stderr 0.004%); path tracer +0.05%, +0.15%, +0.23%
// (stderr 0.10%, 0.16%, 0.22%: ≤ 1.04σ). Printed as "[ emission ]" lines.
#include "support/test_scenes.h"

#include <gtest/gtest.h>
#include <openvdb/tools/Interpolation.h>

#include <algorithm>
#include <cmath>
#include <iostream>

using namespace vdbp;
using namespace vdbp::test;

namespace {

constexpr int kN = 24;
constexpr double kVoxel = 1.0 / 24;
const RGB kSigmaA(3.0, 1.5, 0.6);
const RGB kColor(1.5, 0.7, 0.2);
constexpr double kScale = 2.0;

/// Density: a smooth blob on a floor, 0.25 … 1.2, never 0 inside the cube.
float densityAt(const Vec3 &p) {
    const Vec3 c(0.12, -0.08, 0.05);
    return float(0.25 + 0.95 * std::exp(-(p - c).lengthSqr() / (2 * 0.18 * 0.18)));
}
/// Emission: a smooth wave, 0.2 … 1.8.
float emissionAt(const Vec3 &p) {
    return float(1.0 + 0.8 * std::sin(5.0 * p.x() + 1.0) * std::cos(4.0 * p.y() - 0.5 * p.z()));
}

const Ray kRay{Vec3(2.0, 0.7, -1.3), (Vec3(0.05, -0.1, 0.08) - Vec3(2.0, 0.7, -1.3)).unit()};

/// Gauss–Legendre nodes and weights on [−1, 1].
constexpr double kGL3x[3] = {-0.7745966692414834, 0.0, 0.7745966692414834};
constexpr double kGL3w[3] = {0.5555555555555556, 0.8888888888888888, 0.5555555555555556};
constexpr double kGL5x[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                             0.9061798459386640};
constexpr double kGL5w[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                             0.4786286704993665, 0.2369268850561891};

/// The emission integral along `ray`, by the quadrature of the file comment, `m` sub-intervals
/// per voxel-cell piece. Every lookup is OpenVDB's own trilinear sampler on the grids.
RGB emissionIntegral(const openvdb::FloatGrid &density, const openvdb::FloatGrid &emission,
                     const Ray &ray, int m) {
    auto dAcc = density.getConstAccessor();
    auto eAcc = emission.getConstAccessor();
    const auto &xf = density.transform();  // both grids share it (checked by the caller)
    const auto rho = [&](double t) {
        return double(openvdb::tools::BoxSampler::sample(dAcc, xf.worldToIndex(ray.at(t))));
    };
    const auto le = [&](double t) {
        return double(openvdb::tools::BoxSampler::sample(eAcc, xf.worldToIndex(ray.at(t))));
    };

    // Breakpoints: the ray's crossings of the index planes −1 … n on each axis, inside the
    // trilinear support [−1, n]³.
    const Vec3 i0 = xf.worldToIndex(ray.org), i1 = xf.worldToIndex(ray.at(1.0));
    const Vec3 di = i1 - i0;  // index units per unit t
    double tLo = 0, tHi = kInfinity;
    std::vector<double> cuts;
    for (int a = 0; a < 3; ++a) {
        if (di[a] == 0) continue;
        const double ta = (-1.0 - i0[a]) / di[a], tb = (kN - i0[a]) / di[a];
        tLo = std::max(tLo, std::min(ta, tb));
        tHi = std::min(tHi, std::max(ta, tb));
        for (int k = -1; k <= kN; ++k) cuts.push_back((k - i0[a]) / di[a]);
    }
    cuts.push_back(tLo);
    cuts.push_back(tHi);
    std::sort(cuts.begin(), cuts.end());

    RGB L(0.0), tau(0.0);
    for (size_t k = 0; k + 1 < cuts.size(); ++k) {
        const double a = std::max(cuts[k], tLo), b = std::min(cuts[k + 1], tHi);
        if (!(b > a)) continue;
        for (int s = 0; s < m; ++s) {
            const double sa = a + (b - a) * s / m, sb = a + (b - a) * (s + 1) / m;
            const double half = 0.5 * (sb - sa), mid = 0.5 * (sa + sb);
            // ∫_{sa}^{x} ρ, exact for cubic ρ.
            const auto rhoIntegral = [&](double x) {
                const double h = 0.5 * (x - sa), c = 0.5 * (x + sa);
                double sum = 0;
                for (int q = 0; q < 3; ++q) sum += kGL3w[q] * rho(c + h * kGL3x[q]);
                return h * sum;
            };
            for (int q = 0; q < 5; ++q) {
                const double t = mid + half * kGL5x[q];
                const double r = rho(t), e = le(t), partial = rhoIntegral(t);
                for (int c = 0; c < 3; ++c)
                    L[c] += half * kGL5w[q] * kSigmaA[c] * r * kColor[c] * kScale * e *
                            std::exp(-(tau[c] + kSigmaA[c] * partial));
            }
            const double whole = rhoIntegral(sb);
            for (int c = 0; c < 3; ++c) tau[c] += kSigmaA[c] * whole;
        }
    }
    return L;
}

class HeterogeneousEmission : public testing::Test {
protected:
    static void SetUpTestSuite() {
        dir_ = new TempDir();
        vdb_ = dir_->file("blob.vdb");
        const auto at = [](float (*f)(const Vec3 &)) {
            return [f](int i, int j, int k) { return f(cubeVoxelCenter(kN, kVoxel, Vec3(0, 0, 0), i, j, k)); };
        };
        density_ = makeCubeGrid("density", kN, kVoxel, at(densityAt));
        emission_ = makeCubeGrid("glow", kN, kVoxel, at(emissionAt));
        writeVdb(vdb_, {density_, emission_});
    }
    static void TearDownTestSuite() {
        delete dir_;
        dir_ = nullptr;
        density_.reset();
        emission_.reset();
    }

    static SceneDesc scene(RenderSettings::Integrator integrator) {
        SceneDesc d;
        d.camera = camera(kRay.org, kRay.org + kRay.dir, 1.0, 5, 5);
        VolumeDesc v = volumeDesc(vdb_, kSigmaA, RGB(0.0));
        setColorEmission(v, "glow", kColor, kScale);
        d.volumes.push_back(v);
        d.render.integrator = integrator;
        return d;
    }

    static TempDir *dir_;
    static std::string vdb_;
    static openvdb::FloatGrid::Ptr density_, emission_;
};
TempDir *HeterogeneousEmission::dir_ = nullptr;
std::string HeterogeneousEmission::vdb_;
openvdb::FloatGrid::Ptr HeterogeneousEmission::density_, HeterogeneousEmission::emission_;

void report(const char *what, const RGB &expected, const RayEstimate &e) {
    std::cout << "[ emission ] " << what << ":";
    for (int c = 0; c < 3; ++c)
        std::cout << " " << e.mean[c] << "/" << expected[c] << " (" << (e.mean[c] / expected[c] - 1) * 100
                  << "%, stderr " << e.stdError[c] / expected[c] * 100 << "%)";
    std::cout << std::endl;
}

}  // namespace

TEST_F(HeterogeneousEmission, ReferenceIntegralIsConverged) {
    ASSERT_EQ(density_->transform(), emission_->transform());
    const RGB coarse = emissionIntegral(*density_, *emission_, kRay, 4);
    const RGB fine = emissionIntegral(*density_, *emission_, kRay, 8);
    for (int c = 0; c < 3; ++c) {
        EXPECT_GT(fine[c], 0.1) << "the ray crosses the glow";
        EXPECT_NEAR(coarse[c], fine[c], 1e-7 * fine[c]) << "channel " << c;
    }
    // The medium is really heterogeneous and the ray really absorbed: along it ρ varies by
    // more than 2× and the red optical depth is above 1.
    double rMin = kInfinity, rMax = 0, tau = 0;
    auto acc = density_->getConstAccessor();
    for (double t = 0; t < 5; t += 1e-3) {
        const double r = openvdb::tools::BoxSampler::sample(acc, density_->transform().worldToIndex(kRay.at(t)));
        tau += kSigmaA.r * r * 1e-3;
        if (r > 0.2) { rMin = std::min(rMin, r); rMax = std::max(rMax, r); }
    }
    EXPECT_GT(rMax / rMin, 2.0);
    EXPECT_GT(tau, 1.0);
    std::cout << "[ emission ] reference " << fine.r << " " << fine.g << " " << fine.b << ", red tau "
              << tau << ", density " << rMin << " .. " << rMax << std::endl;
}

TEST_F(HeterogeneousEmission, PhotonMarcherMatchesIntegral) {
    const RGB expected = emissionIntegral(*density_, *emission_, kRay, 8);
    for (double step : {1.0, 0.25}) {
        SceneDesc d = scene(RenderSettings::Integrator::Photon);
        d.render.step = step;
        TestRenderer r(d);
        EXPECT_FALSE(r.scene().needsPhotons()) << "nothing scatters";
        const RayEstimate e = r.evalRay(kRay, 256);
        report(step == 1.0 ? "photon step 1" : "photon step 0.25", expected, e);
        const double bias = step == 1.0 ? 3e-3 : 5e-4;
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(e.mean[c], expected[c], 4 * e.stdError[c] + bias * expected[c])
                << "step " << step << " channel " << c;
            EXPECT_NEAR(e.emission[c], e.mean[c], 1e-12) << "all of it is emission";
        }
    }
}

TEST_F(HeterogeneousEmission, PathTracerMatchesIntegral) {
    const RGB expected = emissionIntegral(*density_, *emission_, kRay, 8);
    TestRenderer r(scene(RenderSettings::Integrator::Path));
    const RayEstimate e = r.evalRay(kRay, 200000);
    report("path", expected, e);
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(e.mean[c], expected[c], 4 * e.stdError[c]) << "channel " << c;
        EXPECT_LT(e.stdError[c], 5e-3 * expected[c]) << "the check should be tight";
    }
}
