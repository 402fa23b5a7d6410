// Walls: infinite planes, finite rectangles, boxes (six rectangles) and triangle meshes.
//
// Every wall is a list of primitives that share a material and a motion. A plane is one-sided
// (its normal points into the particle space; a sphere behind it is pushed back out). A
// rectangle and a triangle are two-sided: the contact normal is from the closest point to the
// sphere's centre. A wall may be translated on a schedule (piecewise-linear keyframes; its
// velocity enters the contact's relative velocity) and removed at a given time (the gate).
#ifndef DEMSVC_WORKER_ENGINE_WALL_H_
#define DEMSVC_WORKER_ENGINE_WALL_H_

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "model/status.h"
#include "worker/engine/vec3.h"

namespace dem {

enum class PrimitiveKind : uint8_t { kPlane, kRectangle, kTriangle };

// Which feature of a triangle is closest to a point.
enum class TriangleFeature : uint8_t { kFace, kEdge0, kEdge1, kEdge2, kVertex0, kVertex1, kVertex2 };

struct WallPrimitive {
  PrimitiveKind kind = PrimitiveKind::kPlane;
  int wall = 0;  // owning wall
  // plane: a = point on it, n = unit normal into the particle space
  // rectangle: a = centre, b = half-extent vector along u, c = half-extent vector along v, n = u x v
  // triangle: a, b, c = vertices, n = unit face normal
  Vec3 a, b, c, n;
  // triangle only: for each edge k (a->b, b->c, c->a) the index of the triangle across it in
  // the same wall (-1 on a boundary edge). Used to keep one contact where a sphere touches
  // several triangles of one mesh at a shared edge or vertex.
  int neighbor[3] = {-1, -1, -1};
};

// Translation of a whole wall over time: offset(t) interpolated linearly between keyframes,
// constant before the first and after the last.
struct WallKeyframe {
  double time = 0;  // s
  Vec3 offset;      // m, added to the wall's initial geometry
};

struct WallMotion {
  std::vector<WallKeyframe> keyframes;                        // sorted by time
  double remove_at = std::numeric_limits<double>::infinity();  // s; the wall vanishes then

  Vec3 OffsetAt(double t) const;
  Vec3 VelocityAt(double t) const;
  Status Validate() const;
};

struct Wall {
  std::string name = "wall";
  int material = 0;
  WallMotion motion;
  int first_primitive = 0;  // range in the simulation's primitive list
  int num_primitives = 0;
};

// A triangle surface (e.g. read from STL).
struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;  // indices into vertices, counter-clockwise
};

// Closest point on primitive `p` (displaced by `offset`) to point x; sets the feature for
// triangles. Returns the closest point; the plane returns the foot of the perpendicular.
Vec3 ClosestPoint(const WallPrimitive& p, Vec3 offset, Vec3 x, TriangleFeature* feature);

}  // namespace dem

#endif  // DEMSVC_WORKER_ENGINE_WALL_H_
