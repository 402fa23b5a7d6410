// Triangle-mesh walls: closest points on triangles and rectangles, conversion of an indexed mesh
// to wall primitives with edge neighbours, and the rule that turns the per-triangle contacts of
// one sphere with one mesh into the contacts that are really there.
//
// Why a rule is needed: a sphere that touches a mesh near a shared edge or vertex is within
// range of several triangles. Summing one contact per triangle doubles the force on a flat seam
// (two triangles both report the seam point) and makes a sphere rolling across the seam feel a
// bump; keeping only the nearest triangle loses the second contact in a concave corner and can
// let a sphere leak through. ResolveMeshContacts keeps exactly the local minima of the distance
// to the mesh surface, each once.
#ifndef DEMSVC_WORKER_ENGINE_TRIANGLE_MESH_H_
#define DEMSVC_WORKER_ENGINE_TRIANGLE_MESH_H_

#include <vector>

#include "model/status.h"
#include "worker/engine/vec3.h"
#include "worker/engine/wall.h"

namespace dem {

// Closest point to p on the triangle (a, b, c), by the Voronoi-region tests of Ericson,
// Real-Time Collision Detection, section 5.1.5. If `feature` is not null it receives the region
// p projects into: kFace (interior), kEdge0 (a-b), kEdge1 (b-c), kEdge2 (c-a), kVertex0 (a),
// kVertex1 (b), kVertex2 (c). Boundaries between regions go to the vertex first, then the edge
// (so a point exactly above an edge reports that edge, above a vertex that vertex). A degenerate
// triangle (collinear or coincident vertices, or a sliver whose angle at a has a sine below
// 1e-7, where rounding would pick the region) is treated as its three edges, so the result is
// finite for finite input and off by at most the sliver's height.
Vec3 ClosestPointOnTriangle(Vec3 p, Vec3 a, Vec3 b, Vec3 c, TriangleFeature* feature);

// Closest point to p on the filled rectangle centre + s * half_u + t * half_v, s, t in [-1, 1];
// half_u and half_v must be orthogonal (a zero half vector gives a segment or a point).
Vec3 ClosestPointOnRectangle(Vec3 p, Vec3 centre, Vec3 half_u, Vec3 half_v);

// OK if every triangle's indices are in range and distinct and every vertex is finite; the
// precondition of MeshToPrimitives for meshes that did not come from ReadStl.
Status ValidateTriangleMesh(const TriangleMesh& mesh);

// One kTriangle primitive per mesh triangle, in the mesh's order, owned by wall `wall`: a, b, c
// are the vertices, n the unit normal of a->b->c (counter-clockwise seen from the side n points
// to; zero for a degenerate triangle), and neighbor[k] the index (in the returned vector) of the
// other triangle on edge k (edge0 = a-b, edge1 = b-c, edge2 = c-a) when exactly two triangles
// use that pair of vertex indices, whatever their windings, and -1 on a boundary edge or a
// non-manifold edge (three or more triangles). Edges are matched by vertex index, so the mesh
// must be welded (ReadStl does it). Requires ValidateTriangleMesh(mesh).ok().
std::vector<WallPrimitive> MeshToPrimitives(const TriangleMesh& mesh, int wall);

// One triangle of a mesh found within contact range of one sphere.
struct MeshContactCandidate {
  int primitive = -1;  // index into the `prims` passed to ResolveMeshContacts
  Vec3 point;          // closest point on that triangle to the sphere's centre (world frame)
  TriangleFeature feature = TriangleFeature::kFace;  // where `point` lies on the triangle
  double distance = 0;                               // |centre - point|
  bool keep = true;                                  // output: whether this candidate is a contact
};

// Decides which candidates of ONE sphere are contacts (sets `keep`, reorders nothing).
// `candidates` must hold every triangle of each mesh whose distance to the centre is below the
// contact range, with point/feature/distance from ClosestPointOnTriangle (a mesh may be
// translated: points are compared with each other, vertices of `prims` only with each other).
// `prims` holds the meshes' primitives as built by MeshToPrimitives (neighbor[] indexing `prims`
// itself). Triangles of different walls (WallPrimitive::wall) are resolved independently: they
// may move differently and each wall's contact is its own, so nothing is shared between them.
//
// The rule. A candidate's point q is a contact only if it is a local minimum of the distance
// to the whole surface. The triangles that contain q are: for a face point, only its own
// triangle; for a point on edge k, the triangles having both end vertices of that edge
// (neighbor[k], or every triangle of a non-manifold edge); for a vertex, every triangle having
// that vertex. If one of those triangles is a candidate whose own closest point is elsewhere,
// that point is strictly nearer (the closest point on a triangle is unique) and q is dropped.
// Then candidates whose points coincide (within 1e-12 x the size of the geometry: the longest
// edge or the largest coordinate of the two triangles and points) are one contact, kept once:
// a face in preference to an edge to a vertex, then the lower candidate index. Consequences:
//   - flat seam, centre above one triangle: its face contact; the neighbour's edge point is
//     dropped (the face is nearer). Centre exactly above the seam: both report the seam point
//     (as edge, or as face by rounding): one kept. So the distance, hence the normal force, is
//     the same on both sides and on the seam: no bump, no double force.
//   - vertex shared by a fan of coplanar triangles: the triangle under the centre has a face
//     (or edge) point and all the fan's vertex/edge points are dropped; centre exactly above
//     the vertex: all report that vertex: one kept.
//   - convex ridge (roof), centre above the ridge: both faces report the ridge point: one edge
//     contact; centre above one face: that face, the other's ridge point is dropped.
//   - concave valley, centre in range of both faces: two distinct face points: both kept (two
//     real contacts, so the sphere is held from both sides).
// Never leaks: the nearest point of the surface passes every test, so at least one candidate
// per wall is kept whenever the wall has one (and if rounding ever dropped all, the nearest).
// A point on an edge or vertex of one triangle that lies inside another triangle without
// sharing its vertices (a T-junction of an unwelded mesh) is not recognised as shared; the
// result is then an extra contact, not a missing one.
void ResolveMeshContacts(const std::vector<WallPrimitive>& prims,
                         std::vector<MeshContactCandidate>& candidates);

}  // namespace dem

#endif  // DEMSVC_WORKER_ENGINE_TRIANGLE_MESH_H_
