// vdb_photon — one heterogeneous medium read from an OpenVDB fog volume.
//
// | parameter (scene key)  | type      | default   | units / meaning                              |
// |------------------------|-----------|-----------|----------------------------------------------|
// | density_grid           | string    | "density" | float fog volume; trilinear lookups          |
// | density_scale          | double    | 1         | multiplies every density value               |
// | sigma_a                | RGB or s  | 0.1       | absorption per unit density per world unit   |
// | sigma_s                | RGB or s  | 1         | scattering per unit density per world unit   |
// | phase_g                | double    | 0         | Henyey–Greenstein mean cosine                |
// | emission.mode          | string    | none      | "color": Le = color·scale·grid;              |
// |                        |           |           | "blackbody": Le = B(offset + t_scale·grid)·scale |
// | transform              | 16 double | identity  | applied after the grid's index-to-world map  |
//
// σ_a(x) = density(x)·density_scale·sigma_a, likewise σ_s; the emission source term is σ_a·Le.
// Lifecycle: construct (grids already loaded and sanitised) → const lookups from many threads,
// each with its own Accessor.
#pragma once

#include "color/blackbody.h"
#include "media/affine.h"
#include "media/dense_copy.h"
#include "media/volume_desc.h"

#include <openvdb/openvdb.h>

#include <functional>

namespace vdbp {

class GridMedium {
public:
    /// Per-thread lookup state (OpenVDB accessors cache tree paths and are not thread-safe).
    struct Accessor {
        openvdb::FloatGrid::ConstAccessor density;
        std::optional<openvdb::FloatGrid::ConstAccessor> emission, mask;
    };

    /// @throw vdbp::Error naming desc.keyPath when a transform is not affine or not invertible.
    /// `blackbodyTable`: for blackbody emission, the table in the rendering space with the
    /// volume's intensity mode and cutoff (null: the default Rec.709 normalised table).
    GridMedium(const VolumeDesc &desc, openvdb::FloatGrid::ConstPtr density,
               openvdb::FloatGrid::ConstPtr emission, openvdb::FloatGrid::ConstPtr mask = nullptr,
               std::shared_ptr<const BlackbodyTable> blackbodyTable = nullptr);

    Accessor accessor() const;

    /// Density (after density_scale) at a world position.
    double density(const Vec3 &pWorld, Accessor &acc) const;
    /// Emitted radiance Le (not yet multiplied by σ_a) at a world position.
    RGB emittedRadiance(const Vec3 &pWorld, Accessor &acc) const;
    /// The emission source term σ_a·Le (or mask·σ_a·Le) at p, given the density there.
    RGB emissionSource(const Vec3 &pWorld, double density, Accessor &acc) const;

    const RGB &sigmaA() const { return sigmaA_; }  ///< per unit of scaled density (density())
    const RGB &sigmaS() const { return sigmaS_; }
    double phaseG() const { return g_; }
    bool hasEmission() const { return bool(emission_); }
    const Box3 &bounds() const { return bounds_; }           ///< world, conservative
    double voxelSize() const { return voxelSize_; }           ///< smallest world voxel edge
    const std::string &name() const { return name_; }
    const openvdb::FloatGrid &densityGrid() const { return *density_; }
    const Affine &indexToWorld() const { return indexToWorld_; }
    /// Bytes of the dense copies its lookups read (media/dense_copy.h), 0 when every grid is
    /// read through its tree.
    uint64_t denseCopyBytes() const;
    int denseCopyCount() const { return bool(denseDensity_) + bool(denseEmission_) + bool(denseMask_); }

    /// Calls f(world box, max density in it) for every leaf and active tile of the density
    /// tree, the box grown by one voxel so trilinear lookups are covered.
    void forEachDensityBlock(const std::function<void(const Box3 &, double)> &f) const;
    /// A lower bound of density() (after density_scale) over a world box: the smallest voxel
    /// value the trilinear lookups there touch, 0 when one of them is not positive or the box
    /// spans more than `maxVoxels` voxels (then it is not worth the lookups).
    double minDensityIn(const Box3 &world, Accessor &acc, long maxVoxels = 4096) const;
    /// Calls f(world box) for every leaf and active tile of the density mask (if any): the
    /// free-flight walk must propose collisions there to collect its emission.
    void forEachMaskBlock(const std::function<void(const Box3 &)> &f) const;
    /// Used to build the emission photon source.
    /// f(centre, volume, size) for every cell that may emit: each active voxel of the emission
    /// grid above 0 (size 1), each active tile in blocks of 8³ voxels (size 8: a tile of 128³
    /// voxels is 4096 blocks, not 2 million voxels), and each voxel next to an emitting voxel
    /// (size 1), whose cell the trilinear lookups reach. `size` is the cell's edge in index voxels, `volume` its
    /// world volume.
    void forEachEmissionVoxel(const std::function<void(const Vec3 &, double, int)> &f) const;
    double voxelVolume() const { return voxelVolume_; }
    /// Index-to-world map of the emission grid (identity when there is none).
    const Affine &emissionIndexToWorld() const { return emissionIndexToWorld_; }

private:
    static Affine gridIndexToWorld(const openvdb::GridBase &grid, const std::string &where);
    static Box3 worldBoxOfIndexBox(const Affine &indexToWorld, const openvdb::CoordBBox &b,
                                   double grow);

    std::string name_;
    openvdb::FloatGrid::ConstPtr density_, emission_, mask_;
    std::unique_ptr<DenseCopy> denseDensity_, denseEmission_, denseMask_;  ///< null: the tree
    Affine indexToWorld_, worldToIndex_, emissionWorldToIndex_, emissionIndexToWorld_,
        maskWorldToIndex_;
    RGB sigmaA_, sigmaS_;
    double densityScale_ = 1, g_ = 0;
    EmissionDesc emissionDesc_;
    std::shared_ptr<const BlackbodyTable> blackbody_;
    Box3 bounds_;
    double voxelSize_ = 1, voxelVolume_ = 1;
};

}  // namespace vdbp
