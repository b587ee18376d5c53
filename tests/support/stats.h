// vdb_photon tests — small statistics toolkit: numerical quadrature, the chi-square test.
//
// Chi-square test as in Mitsuba 3's mi.chi2.ChiSquareTest: histogram the samples, integrate the
// density over each bin for the expected counts, pool bins expecting fewer than 5 samples, and
// compare the statistic's p-value with a Šidák-corrected significance level.
#pragma once

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace vdbp::test {

/// Adaptive Simpson integration of f over [a, b] to about `tol` absolute error.
double integrate(const std::function<double(double)> &f, double a, double b, double tol = 1e-10,
                 int maxDepth = 50);

/// Upper tail Q(dof/2, chi2/2) of the chi-square distribution: the p-value of the statistic.
double chi2PValue(double chi2, int dof);

/// Šidák-corrected per-test significance so that `tests` independent tests together keep the
/// family-wise level `alpha`.
inline double sidak(double alpha, int tests) { return 1.0 - std::pow(1.0 - alpha, 1.0 / tests); }

/// @brief Result of chiSquare(): the statistic, its degrees of freedom and p-value.
struct Chi2Result {
    double chi2 = 0;
    int dof = 0;
    double pValue = 1;
    int pooledBins = 0;  ///< bins pooled because they expected fewer than 5 samples
    std::string describe() const;
};

/// Pearson's chi-square test of `observed` counts against `expected` counts (same total),
/// pooling every bin with expected < minExpected into one.
Chi2Result chiSquare(const std::vector<double> &observed, const std::vector<double> &expected,
                     double minExpected = 5.0);

}  // namespace vdbp::test
