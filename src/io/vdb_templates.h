// vdb_photon — OpenVDB's grid and tree classes for the value types vdb_photon uses, instantiated
// once (vdb_templates_*.cpp) instead of in every file that touches a grid.
//
// Grid<T> and Tree<T> have virtual members, so every translation unit that makes or copies a
// FloatGrid emits the whole class: I/O, copying, merging, pruning, statistics. That was 10–30 s
// of compiling per file at -O3 (16.4 s against 5.5 s for a file that creates one grid). The
// `extern template` declarations below stop that; the definitions are compiled once, in
// vdb_templates_scalar.cpp and vdb_templates_vector.cpp.
//
// This header is the core library's precompiled header, reused by the targets that link it
// and included before anything else in each of their files that reaches an OpenVDB header
// (cmake/VdbpOpenVdbPch.cmake), so the declarations precede every use. Built without
// precompiled headers (CMAKE_DISABLE_PRECOMPILE_HEADERS=ON) each file instantiates what it
// uses, as before: slower to compile, the same program.
#pragma once

#include <openvdb/openvdb.h>

// The tree types: float and double (density, temperature, flame), vec3s and vec3d (velocity),
// the mask (topology unions in compare/).
#define VDBP_FOR_EACH_VDB_TREE(X)                                                                \
    X(openvdb::FloatTree)                                                                        \
    X(openvdb::DoubleTree)                                                                       \
    X(openvdb::Vec3STree)                                                                        \
    X(openvdb::Vec3DTree)                                                                        \
    X(openvdb::MaskTree)

#define VDBP_EXTERN_VDB_TREE(TreeT)                                                              \
    extern template class openvdb::Grid<TreeT>;                                                  \
    extern template class openvdb::tree::Tree<TreeT::RootNodeType>;
VDBP_FOR_EACH_VDB_TREE(VDBP_EXTERN_VDB_TREE)
#undef VDBP_EXTERN_VDB_TREE

/// The definitions for one tree type (in vdb_templates_*.cpp; a definition may follow the
/// declaration above in the same file).
#define VDBP_INSTANTIATE_VDB_TREE(TreeT)                                                         \
    template class openvdb::Grid<TreeT>;                                                         \
    template class openvdb::tree::Tree<TreeT::RootNodeType>;
