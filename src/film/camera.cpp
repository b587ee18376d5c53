#include "film/camera.h"

#include "core/error.h"

namespace vdbp {

Camera::Camera(const CameraDesc &d) : pos_(d.position), w_(d.width), h_(d.height) {
    forward_ = d.lookAt - d.position;
    if (!(forward_.length() > 0)) throw inputError("camera.look_at", "equals camera.position");
    forward_.normalize();
    right_ = forward_.cross(d.up);
    if (!(right_.length() > 1e-12))
        throw inputError("camera.up", "is parallel to the viewing direction");
    right_.normalize();
    up_ = right_.cross(forward_);
    tanHalf_ = std::tan(0.5 * d.fovDeg * kPi / 180.0);
    aspect_ = double(w_) / double(h_);
}

Ray Camera::generateRay(double px, double py) const {
    const double sx = (2.0 * px / w_ - 1.0) * tanHalf_ * aspect_;
    const double sy = (1.0 - 2.0 * py / h_) * tanHalf_;
    Vec3 dir = forward_ + right_ * sx + up_ * sy;
    dir.normalize();
    return {pos_, dir};
}

}  // namespace vdbp
