// The skin quality metrics in one include: volumes (mesh_volume.hpp), point-inside-skin
// (inside_mesh.hpp), cross-sections and the candy-wrapper measure (cross_section.hpp),
// self-intersections (self_intersection.hpp) and the foot-sole height error (sole_height.hpp).
// Each header documents its definition and sources.
#pragma once

#include "osimskin/deform/sole_height.hpp"
#include "osimskin/geometry/cross_section.hpp"
#include "osimskin/geometry/inside_mesh.hpp"
#include "osimskin/geometry/mesh_volume.hpp"
#include "osimskin/geometry/self_intersection.hpp"
