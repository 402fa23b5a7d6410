// Editing a parsed JSON tree by field path, and writing it back as text: what a scene sweep
// does to its scene (scene_input.h), on demd and on the worker alike.
//
// A path names keys and array indices the way messages name fields:
//   "default_interaction.sliding_friction", "insertion[0].seed", "walls[2].motion.keyframes[1]"
// Keys are letters, digits and '_'. A key an object does not have is added at its end (an
// empty object on the way to the last step); an index must be within its array.
#ifndef DEMSVC_WORKER_SCENE_JSON_PATCH_H_
#define DEMSVC_WORKER_SCENE_JSON_PATCH_H_

#include <string>
#include <string_view>

#include "model/status.h"
#include "worker/scene/json.h"

namespace dem::scene {

// Sets the value at `path` in `root`. InvalidArgument naming the path and the step that does
// not fit (an index past the end, a number where an object is).
Status SetJsonPath(Json* root, std::string_view path, Json value);

// The value as JSON text, pretty-printed (two spaces), members in their order. Numbers are
// written with as few digits as read back to the same double, so that the text parses to the
// same values bit for bit.
std::string WriteJson(const Json& v);

}  // namespace dem::scene

#endif  // DEMSVC_WORKER_SCENE_JSON_PATCH_H_
