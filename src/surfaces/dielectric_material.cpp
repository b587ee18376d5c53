#include "surfaces/dielectric_material.h"

namespace vdbp {

double DielectricMaterial::fresnel(double cosI, double eta) {
    const double sin2T = (1.0 - cosI * cosI) / (eta * eta);
    if (sin2T >= 1.0) return 1.0;
    const double cosT = std::sqrt(1.0 - sin2T);
    const double rs = (cosI - eta * cosT) / (cosI + eta * cosT);
    const double rp = (eta * cosI - cosT) / (eta * cosI + cosT);
    return 0.5 * (rs * rs + rp * rp);
}

bool DielectricMaterial::sample(const Vec3 &dIn, const Vec3 &n, double u1, double,
                                SurfaceSample &s) const {
    // Orient the normal against the ray; η = η_t / η_i.
    double cosI = -dIn.dot(n);
    Vec3 nf = n;
    double eta = ior_;
    if (cosI < 0) {  // leaving the inside
        cosI = -cosI;
        nf = -n;
        eta = 1.0 / ior_;
    }
    cosI = std::min(cosI, 1.0);
    const double F = fresnel(cosI, eta);
    s.weight = RGB(1.0);
    if (u1 < F) {
        s.dir = reflect(dIn, nf).unit();
        s.radianceScale = 1.0;
        s.transmitted = false;
        return true;
    }
    // Snell: t = d/η + (cosI/η − cosT)·n_f.
    const double cosT = std::sqrt(std::max(0.0, 1.0 - (1.0 - cosI * cosI) / (eta * eta)));
    s.dir = (dIn / eta + nf * (cosI / eta - cosT)).unit();
    s.radianceScale = 1.0 / (eta * eta);
    s.transmitted = true;
    return true;
}

}  // namespace vdbp
