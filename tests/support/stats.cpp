#include "support/stats.h"

#include <algorithm>
#include <sstream>

namespace vdbp::test {

namespace {

double simpson(const std::function<double(double)> &f, double a, double b, double fa, double fm,
               double fb, double whole, double tol, int depth) {
    const double m = 0.5 * (a + b);
    const double lm = 0.5 * (a + m), rm = 0.5 * (m + b);
    const double flm = f(lm), frm = f(rm);
    const double left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
    const double right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
    const double delta = left + right - whole;
    if (depth <= 0 || std::abs(delta) <= 15.0 * tol) return left + right + delta / 15.0;
    return simpson(f, a, m, fa, flm, fm, left, 0.5 * tol, depth - 1) +
           simpson(f, m, b, fm, frm, fb, right, 0.5 * tol, depth - 1);
}

/// Regularised lower incomplete gamma P(a, x) by its series (x < a + 1).
double gammaPSeries(double a, double x) {
    double sum = 1.0 / a, term = sum;
    for (int n = 1; n < 100000; ++n) {
        term *= x / (a + n);
        sum += term;
        if (std::abs(term) < std::abs(sum) * 1e-15) break;
    }
    return sum * std::exp(-x + a * std::log(x) - std::lgamma(a));
}

/// Regularised upper incomplete gamma Q(a, x) by its continued fraction (x >= a + 1), Lentz.
double gammaQContinuedFraction(double a, double x) {
    const double tiny = 1e-300;
    double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
    for (int i = 1; i < 100000; ++i) {
        const double an = -i * (i - a);
        b += 2.0;
        d = an * d + b;
        if (std::abs(d) < tiny) d = tiny;
        c = b + an / c;
        if (std::abs(c) < tiny) c = tiny;
        d = 1.0 / d;
        const double delta = d * c;
        h *= delta;
        if (std::abs(delta - 1.0) < 1e-15) break;
    }
    return std::exp(-x + a * std::log(x) - std::lgamma(a)) * h;
}

}  // namespace

double integrate(const std::function<double(double)> &f, double a, double b, double tol,
                 int maxDepth) {
    const double fa = f(a), fb = f(b), fm = f(0.5 * (a + b));
    const double whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
    return simpson(f, a, b, fa, fm, fb, whole, tol, maxDepth);
}

double chi2PValue(double chi2, int dof) {
    if (!(chi2 >= 0)) return 0.0;
    if (std::isinf(chi2)) return 0.0;
    if (dof <= 0) return 1.0;
    const double a = 0.5 * dof, x = 0.5 * chi2;
    if (x == 0) return 1.0;
    if (x < a + 1.0) return 1.0 - gammaPSeries(a, x);
    return gammaQContinuedFraction(a, x);
}

std::string Chi2Result::describe() const {
    std::ostringstream os;
    os << "chi2 = " << chi2 << ", dof = " << dof << ", p = " << pValue << " (" << pooledBins
       << " bins pooled)";
    return os.str();
}

Chi2Result chiSquare(const std::vector<double> &observed, const std::vector<double> &expected,
                     double minExpected) {
    Chi2Result r;
    double pooledObs = 0, pooledExp = 0;
    int cells = 0;
    for (size_t i = 0; i < observed.size() && i < expected.size(); ++i) {
        if (expected[i] < minExpected) {
            pooledObs += observed[i];
            pooledExp += expected[i];
            ++r.pooledBins;
            continue;
        }
        r.chi2 += (observed[i] - expected[i]) * (observed[i] - expected[i]) / expected[i];
        ++cells;
    }
    if (r.pooledBins > 0) {
        if (pooledExp > 0) {
            r.chi2 += (pooledObs - pooledExp) * (pooledObs - pooledExp) / pooledExp;
            ++cells;
        } else if (pooledObs > 0) {
            r.chi2 = std::numeric_limits<double>::infinity();  // samples where the pdf is 0
        }
    }
    r.dof = cells - 1;
    r.pValue = chi2PValue(r.chi2, r.dof);
    return r;
}

}  // namespace vdbp::test
