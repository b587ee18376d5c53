#include "surfaces/material.h"

#include "surfaces/dielectric_material.h"
#include "surfaces/diffuse_material.h"
#include "surfaces/mirror_material.h"
#include "surfaces/occluder_material.h"

namespace vdbp {

std::unique_ptr<Material> createMaterial(const MaterialDesc &d) {
    switch (d.type) {
        case MaterialDesc::Type::Diffuse:
            return std::make_unique<DiffuseMaterial>(d.albedo);
        case MaterialDesc::Type::Dielectric:
            return std::make_unique<DielectricMaterial>(d.ior);
        case MaterialDesc::Type::Mirror:
            return std::make_unique<MirrorMaterial>();
        case MaterialDesc::Type::Occluder:
            return std::make_unique<OccluderMaterial>();
    }
    return nullptr;
}

}  // namespace vdbp
