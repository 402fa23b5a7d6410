// Snapshot output for visualisation and analysis: VTK XML PolyData (.vtp) of the component
// spheres, a per-body CSV, a ParaView collection (.pvd) tying the frames to times, and a .vtp
// of the walls.
//
// All files are ASCII with every double printed as %.17g (locale-independent), so values read
// back are bit-identical. Each file is written to `path + ".tmp"` and renamed onto `path`, so a
// reader never sees a half-written file. Errors name the path and the system's reason.
#ifndef DEMSVC_WORKER_ENGINE_SNAPSHOT_WRITER_H_
#define DEMSVC_WORKER_ENGINE_SNAPSHOT_WRITER_H_

#include <string>
#include <vector>

#include "worker/engine/snapshot.h"
#include "model/status.h"
#include "worker/engine/vec3.h"
#include "worker/engine/wall.h"

namespace dem {

// One point per component sphere (Verts cells, so ParaView shows them; use the "Point
// Gaussian" representation with radius as the scale array). Point data: radius (Float64),
// body_id, group, template_id (Int32), velocity (3: the body's velocity at the sphere's centre,
// v + w x (x_sphere - x_com)), angular_velocity (3), orientation (4: w, x, y, z). Field data:
// TIME (s) and CYCLE (step). Fails with InvalidArgument if a sphere names a body that is not
// in s.bodies.
Status WriteSnapshotVtp(const std::string& path, const Snapshot& s);

// Header id,template,group,mass_kg,x_m,y_m,z_m,qw,qx,qy,qz,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,
// wy_rad_s,wz_rad_s and one row per body, in s.bodies order.
Status WriteBodiesCsv(const std::string& path, const Snapshot& s);

struct PvdEntry {
  double time = 0;
  std::string file;  // relative to the .pvd's directory
  int part = 0;
};

// A ParaView collection: one DataSet per entry, in the order given.
Status WritePvd(const std::string& path, const std::vector<PvdEntry>& entries);

// One polygon per primitive of each active wall, displaced by the wall's offset: a rectangle
// as a quad (a-b-c, a+b-c, a+b+c, a-b+c), a triangle as a triangle, a plane as a square of
// half size plane_half_size centred on its point, perpendicular to its normal. Every polygon
// is wound counter-clockwise about the primitive's normal. Cell data: wall_id (Int32) and
// kind (Int32: 0 plane, 1 rectangle, 2 triangle). wall_offsets and active must have one entry
// per wall, and each wall's primitive range must lie inside prims (else InvalidArgument).
Status WriteWallsVtp(const std::string& path, const std::vector<Wall>& walls,
                     const std::vector<WallPrimitive>& prims,
                     const std::vector<Vec3>& wall_offsets, const std::vector<bool>& active,
                     double plane_half_size);

}  // namespace dem

#endif  // DEMSVC_WORKER_ENGINE_SNAPSHOT_WRITER_H_
