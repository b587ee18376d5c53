#include "surfaces/triangles.h"

namespace vdbp {

Box3 TriangleSoup::bounds() const {
    Box3 b;
    for (const Vec3 &v : vertices) b.extend(v);
    return b;
}

unsigned TriangleSoup::attach(RTCDevice device, RTCScene scene) const {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    float *v = static_cast<float *>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), vertices.size()));
    unsigned *i = static_cast<unsigned *>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), triangles()));
    if (v && i) {
        for (size_t k = 0; k < vertices.size(); ++k)
            for (int c = 0; c < 3; ++c) v[3 * k + c] = float(vertices[k][c]);
        for (size_t k = 0; k < indices.size(); ++k) i[k] = indices[k];
    }
    rtcCommitGeometry(g);
    const unsigned id = rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
    return id;
}

void TriangleSoup::refine(const Ray &ray, unsigned prim, double tApprox, const Vec3 &ng, double &t,
                          Vec3 &n) const {
    t = tApprox;
    n = ng.unit();
    if (size_t(prim) >= triangles()) return;
    const Vec3 &a = vertices[indices[3 * prim]], &b = vertices[indices[3 * prim + 1]],
               &c = vertices[indices[3 * prim + 2]];
    const Vec3 cr = (b - a).cross(c - a);
    const double len = cr.length();
    if (!(len > 0)) return;
    n = cr / len;
    const double denom = ray.dir.dot(n);
    if (denom == 0) return;
    const double th = (a - ray.org).dot(n) / denom;
    if (std::isfinite(th)) t = th;
}

}  // namespace vdbp
