// vdb_photon — blackbody emission (see blackbody.h).
#include "color/blackbody.h"

#include "color/cie1931_cmf.h"
#include "core/error.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <array>
#include <cmath>

namespace vdbp {
namespace {

// CIE 15:2004 radiation constants (the values colour-science uses, so the checked-in Planckian
// locus of the tests is reproduced to rounding).
constexpr double kC1 = 3.741771e-16;  // 2πhc², W·m²
constexpr double kC2 = 1.4388e-2;     // hc/k, m·K (ITS-90)
// Below this temperature nothing is emitted whatever the cutoff (Y < 1e-50 W·sr⁻¹·m⁻²).
constexpr double kMinK = 100.0;

/// c1 / (π λ⁵) per tabulated wavelength, in W·sr⁻¹·m⁻²·nm⁻¹ (λ⁵ in m⁵, then per nm: 1e-9).
const std::array<double, cie::kCmfCount> &planckPrefactor() {
    static const std::array<double, cie::kCmfCount> table = [] {
        std::array<double, cie::kCmfCount> t{};
        for (int i = 0; i < cie::kCmfCount; ++i) {
            const double l = (cie::kCmfFirstNm + i) * 1e-9;
            t[i] = kC1 / (kPi * std::pow(l, 5)) * 1e-9;
        }
        return t;
    }();
    return table;
}

}  // namespace

std::optional<BlackbodyIntensity> parseBlackbodyIntensity(const std::string &name) {
    if (name == "normalized") return BlackbodyIntensity::Normalized;
    if (name == "physical") return BlackbodyIntensity::Physical;
    return std::nullopt;
}

const char *toString(BlackbodyIntensity mode) {
    return mode == BlackbodyIntensity::Physical ? "physical" : "normalized";
}

RGB blackbodyXyz(double kelvin) {
    if (!(kelvin > 0)) return RGB(0.0);
    const auto &pre = planckPrefactor();
    RGB xyz(0.0);
    for (int i = 0; i < cie::kCmfCount; ++i) {
        const double l = (cie::kCmfFirstNm + i) * 1e-9;
        const double b = pre[i] / std::expm1(kC2 / (l * kelvin));  // 1 nm bin
        xyz += RGB(cie::kCmf[i][0], cie::kCmf[i][1], cie::kCmf[i][2]) * b;
    }
    return xyz;
}

Xy blackbodyChromaticity(double kelvin) { return xyOf(blackbodyXyz(kelvin)); }

BlackbodyTable::BlackbodyTable() : BlackbodyTable(Options()) {}

BlackbodyTable::BlackbodyTable(const Options &options) : options_(options) {
    if (!(options_.cutoffK >= 0 && options_.cutoffK < kMaxK))
        throw Error(kExitBadInput, "blackbody cutoff temperature " +
                                       std::to_string(options_.cutoffK) +
                                       " K is outside [0, 40000) K");
    options_.cutoffK = std::max(options_.cutoffK, kMinK);
    const size_t n = size_t(std::ceil((kMaxK - options_.cutoffK) / kStepK)) + 2;
    table_.resize(n);
    // ~8000 entries of 471 wavelengths: ~30 ms of expm1 on one core, a fire scene's largest
    // serial cost before its first ray. Each entry is independent, so the threads give the
    // same table bit for bit.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 256), [&](const tbb::blocked_range<size_t> &r) {
        for (size_t i = r.begin(); i != r.end(); ++i) {
            const RGB xyz = blackbodyXyz(options_.cutoffK + double(i) * kStepK);
            table_[i].rgb = max(options_.xyzToRgb * (xyz / xyz.g), RGB(0.0));
            table_[i].logY = std::log(xyz.g);
        }
    });
}

RGB BlackbodyTable::evaluate(double kelvin) const {
    if (!(kelvin >= options_.cutoffK)) return RGB(0.0);
    const RGB xyz = blackbodyXyz(std::min(kelvin, kMaxK));
    const RGB rgb = max(options_.xyzToRgb * (xyz / xyz.g), RGB(0.0));
    return options_.intensity == BlackbodyIntensity::Physical ? rgb * xyz.g : rgb;
}

RGB BlackbodyTable::operator()(double kelvin) const {
    if (!(kelvin >= options_.cutoffK)) return RGB(0.0);
    const double f = (std::min(kelvin, kMaxK) - options_.cutoffK) / kStepK;
    const size_t i = std::min(size_t(f), table_.size() - 2);
    const double t = f - double(i);
    const Entry &a = table_[i], &b = table_[i + 1];
    const RGB rgb = a.rgb * (1.0 - t) + b.rgb * t;
    if (options_.intensity == BlackbodyIntensity::Normalized) return rgb;
    return rgb * std::exp(a.logY * (1.0 - t) + b.logY * t);
}

const BlackbodyTable &blackbody() {
    static const BlackbodyTable table;
    return table;
}

}  // namespace vdbp
