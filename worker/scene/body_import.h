// Bodies read from a CSV file, for an imported insertion block: a packing settled once and
// started from by many runs (as LIGGGHTS's read_data or Yade's ymport). The engine's own
// snapshot CSV (snap_NNNNNN.csv) is such a file; columns are found by their header names:
//
//   template        required: the template's name, or its index in the scene's templates
//   x_m, y_m, z_m   required: the centre of mass, m
//   qw, qx, qy, qz  optional (all four): the orientation, body (principal) frame to world
//   vx_m_s, ...     optional (all three): velocity, m/s
//   wx_rad_s, ...   optional (all three): angular velocity, rad/s, world frame
//   group           optional: integer [0, 1000]
//   mass_kg         optional: checked against the template's mass at the scene's density
//   scale           optional: the body's size relative to its template (a size distribution's
//                   class; > 0, default 1)
//   id              optional: ignored (the bodies are numbered anew)
//
// Any other column is an error (a typo never passes silently), as is a row that is not
// numbers where numbers are due, a non-unit quaternion or more rows than the sphere limit.
#ifndef DEMSVC_WORKER_SCENE_BODY_IMPORT_H_
#define DEMSVC_WORKER_SCENE_BODY_IMPORT_H_

#include <functional>
#include <string>
#include <vector>

#include "model/status.h"
#include "worker/engine/simulation.h"
#include "worker/scene/scene.h"

namespace dem::scene {

// The engine template of scene template `index` at `scale` (adding a scaled copy if needed).
using TemplateOf = std::function<Result<int>(int index, double scale)>;

// Reads block `b`'s file. `where` prefixes every message ("scene.json: insertion[0] (pack)");
// `template_of` gives each row's engine template, prepared in `sim`.
Result<std::vector<BodyInit>> ImportBodies(const Scene& scene, const InsertionBlock& b,
                                           const std::string& where,
                                           const TemplateOf& template_of,
                                           const Simulation& sim);

// The bodies of a CSV file `path` (as above) against the scene's templates alone: `sim` gets
// the scene's materials and templates (and any scaled copies), which the bodies' template ids
// refer to. For analysing a snapshot (dem-worker repose).
Result<std::vector<BodyInit>> ReadBodiesFile(const Scene& scene, const std::string& path,
                                             Simulation* sim);

}  // namespace dem::scene

#endif  // DEMSVC_WORKER_SCENE_BODY_IMPORT_H_
