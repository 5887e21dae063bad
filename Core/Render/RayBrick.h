// DarkSheet core: the brick of a distributed render.
//
// With P ranks, space is cut into axis-aligned bricks (ParaView's kd-tree cuts, one box per
// rank) and every rank holds every tet that meets its brick. Each rank integrates only the
// part of each ray inside its brick, so the ranks' ray segments are consecutive and their
// front-to-back "over" (IceT's ordered compositing) equals the single-rank integral:
// emission-absorption over [a, c] is the "over" of [a, b] and [b, c] for any b. Tets are
// never split (that would change their density m / |V|); their chords are cut at the
// brick's faces instead. Faces of the union of all bricks are unbounded (+-infinity), so
// nothing on the outside of the union is lost to rounding.
#pragma once

#include "Core/Render/Camera.h"

#include <glm/vec3.hpp>

#include <limits>

namespace darksheet
{

struct RayBrick
{
  bool Enabled = false;
  glm::dvec3 Min{ -std::numeric_limits<double>::infinity() };
  glm::dvec3 Max{ std::numeric_limits<double>::infinity() };
};

/// The ray parameter interval [t0, t1] of `ray` inside the brick (t0 >= t1: the ray misses
/// it; a disabled brick gives (-inf, +inf)). The crossing of the plane x_a = c is always
/// (c - origin_a) / direction_a, whichever side of it a brick lies, so two bricks sharing
/// a face get the same t there, bit for bit, and their intervals meet without gap or
/// overlap.
void BrickInterval(const RayBrick& brick, const Ray& ray, double& t0, double& t1);

/// Throws darksheet::Error naming `who` unless the brick is disabled or Min <= Max with
/// no NaN (faces may be infinite).
void ValidateBrick(const RayBrick& brick, const char* who);

} // namespace darksheet
