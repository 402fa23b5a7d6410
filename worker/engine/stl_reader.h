// Reading and writing STL triangle surfaces (ASCII and binary) for mesh walls.
//
// ReadStl returns an indexed TriangleMesh whose duplicate vertices are welded, so triangles that
// share an edge in the file share its two vertex indices and MeshToPrimitives can link them as
// neighbours (that link is what keeps a sphere rolling over a seam at one contact).
#ifndef DEMSVC_WORKER_ENGINE_STL_READER_H_
#define DEMSVC_WORKER_ENGINE_STL_READER_H_

#include <string>

#include "model/status.h"
#include "worker/engine/wall.h"

namespace dem {

// Reads the STL file at `path` and multiplies every coordinate by `scale` (e.g. 0.001 for a file
// in millimetres; it must be finite and > 0, a negative one would turn the surface inside out).
//
// Format detection: a file is binary when it is at least 84 bytes long and its size is exactly
// 84 + 50 * (the little-endian triangle count at byte 80). That test comes first because many
// binary exporters start their 80-byte header with "solid"; otherwise a file that starts with
// "solid" is parsed as ASCII (keywords in any case, any whitespace, CRLF, several
// solid/endsolid blocks), and anything else is an error.
//
// Welding: after scaling, vertices closer than 1e-9 x the diagonal of the mesh's bounding box
// (exact duplicates included) become one vertex, the first one met; triangles keep the file's
// order and vertex order (so the winding, and the normal from it, is the file's; the normals
// stored in the file are ignored).
//
// Errors (never a crash, whatever the bytes): the message starts with the path and names the
// place, e.g. "mesh.stl: line 12: expected 'vertex', got 'vertx'" for ASCII or
// "mesh.stl: triangle 7: vertex 2 has a non-finite coordinate" for binary; triangles are
// numbered from 0 in file order. Rejected: a file that cannot be opened (kNotFound) or read
// (kIoError); a truncated or over-long binary file; a syntax error or a missing 'endsolid';
// a non-finite coordinate (also after scaling); a file with no triangles; a triangle with zero
// area after welding (height below 1e-12 x its longest edge; such slivers would break the
// edge-neighbour links, so the file has to be repaired rather than silently altered).
Result<TriangleMesh> ReadStl(const std::string& path, double scale = 1.0);

// Writes `mesh` as ASCII STL ("solid mesh" ... "endsolid mesh") with 17 significant digits, so
// ReadStl(path) gives back the same coordinates bit for bit. The facet normals written are the
// unit normals of the counter-clockwise vertex order (0 0 0 for a degenerate triangle).
// kInvalidArgument if a triangle refers to a vertex that does not exist; kIoError if the file
// cannot be written.
Status WriteStlAscii(const std::string& path, const TriangleMesh& mesh);

}  // namespace dem

#endif  // DEMSVC_WORKER_ENGINE_STL_READER_H_
