#include "worker/engine/snapshot_writer.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string_view>
#include <unordered_map>

#include "model/xml.h"

namespace dem {
namespace {

// Buffered output to `path + ".tmp"`, renamed onto `path` by Commit(). A writer destroyed
// without a successful Commit() removes its temporary file.
class AtomicFile {
 public:
  explicit AtomicFile(std::string path) : path_(std::move(path)), tmp_(path_ + ".tmp") {
    buffer_.reserve(kFlushAt + 256);
  }
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile() {
    if (file_ != nullptr) {
      std::fclose(file_);
      std::remove(tmp_.c_str());
    }
  }

  Status Open() {
    file_ = std::fopen(tmp_.c_str(), "wb");
    if (file_ == nullptr) return Error("cannot open " + tmp_ + " for writing", errno);
    return Status::Ok();
  }

  void Put(std::string_view s) {
    buffer_.append(s);
    if (buffer_.size() >= kFlushAt) Flush();
  }
  void Put(char c) {
    buffer_.push_back(c);
    if (buffer_.size() >= kFlushAt) Flush();
  }
  // %.17g, independent of the C locale.
  void PutDouble(double v) {
    char buf[64];
    auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 17);
    Put(std::string_view(buf, static_cast<size_t>(r.ptr - buf)));
  }
  void PutInt(long long v) {
    char buf[32];
    auto r = std::to_chars(buf, buf + sizeof buf, v);
    Put(std::string_view(buf, static_cast<size_t>(r.ptr - buf)));
  }

  Status Commit() {
    Flush();
    if (write_errno_ == 0 && std::fflush(file_) != 0) write_errno_ = errno ? errno : EIO;
    if (write_errno_ == 0 && std::ferror(file_)) write_errno_ = EIO;
    const int close_rc = std::fclose(file_);
    file_ = nullptr;
    if (write_errno_ == 0 && close_rc != 0) write_errno_ = errno ? errno : EIO;
    if (write_errno_ != 0) {
      std::remove(tmp_.c_str());
      return Error("cannot write " + tmp_, write_errno_);
    }
    if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
      const int e = errno;
      std::remove(tmp_.c_str());
      return Error("cannot rename " + tmp_ + " to " + path_, e);
    }
    return Status::Ok();
  }

 private:
  static constexpr size_t kFlushAt = 1 << 20;

  void Flush() {
    if (buffer_.empty()) return;
    if (write_errno_ == 0) {
      errno = 0;
      if (std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size()) {
        write_errno_ = errno ? errno : EIO;
      }
    }
    buffer_.clear();
  }

  static Status Error(const std::string& what, int err) {
    return Status::IoError(what + ": " + std::strerror(err));
  }

  std::string path_;
  std::string tmp_;
  std::FILE* file_ = nullptr;
  std::string buffer_;
  int write_errno_ = 0;
};

constexpr int kValuesPerLine = 6;

// Emits `count` tuples of `components` values each, get(i, k) giving component k of tuple i.
template <class Get>
void PutDoubleArray(AtomicFile& f, const char* name, int components, size_t count, Get get) {
  f.Put("        <DataArray type=\"Float64\" Name=\"");
  f.Put(name);
  f.Put('"');
  if (components != 1) {
    f.Put(" NumberOfComponents=\"");
    f.PutInt(components);
    f.Put('"');
  }
  f.Put(" format=\"ascii\">\n");
  for (size_t i = 0; i < count; ++i) {
    f.Put("          ");
    for (int k = 0; k < components; ++k) {
      if (k) f.Put(' ');
      f.PutDouble(get(i, k));
    }
    f.Put('\n');
  }
  f.Put("        </DataArray>\n");
}

template <class Get>
void PutIntArray(AtomicFile& f, const char* type, const char* name, size_t count, Get get) {
  f.Put("        <DataArray type=\"");
  f.Put(type);
  f.Put("\" Name=\"");
  f.Put(name);
  f.Put("\" format=\"ascii\">\n");
  for (size_t i = 0; i < count; ++i) {
    if (i % kValuesPerLine == 0) f.Put("          ");
    f.PutInt(get(i));
    f.Put((i % kValuesPerLine == kValuesPerLine - 1 || i + 1 == count) ? '\n' : ' ');
  }
  f.Put("        </DataArray>\n");
}

void PutHeader(AtomicFile& f, const char* type) {
  f.Put("<?xml version=\"1.0\"?>\n<VTKFile type=\"");
  f.Put(type);
  f.Put("\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
}

// Unit vectors u, v with u x v = n (n unit, or at least nonzero).
void TangentBasis(Vec3 n, Vec3* u, Vec3* v) {
  const double len = Norm(n);
  if (!(len > 0)) n = {0, 0, 1};
  else n = (1.0 / len) * n;
  // Start from the axis least aligned with n.
  Vec3 axis{1, 0, 0};
  if (std::fabs(n.y) < std::fabs(n.x) && std::fabs(n.y) <= std::fabs(n.z)) axis = {0, 1, 0};
  else if (std::fabs(n.z) < std::fabs(n.x) && std::fabs(n.z) < std::fabs(n.y)) axis = {0, 0, 1};
  Vec3 uu = Cross(axis, n);
  uu = (1.0 / Norm(uu)) * uu;
  *u = uu;
  *v = Cross(n, uu);
}

}  // namespace

std::vector<int> SphereBodyIndex(const Snapshot& s) {
  const size_t n = s.spheres.size();
  std::vector<int> body_index(n, -1);
  std::unordered_map<int, int> by_id;
  bool dense = true;  // bodies[i].id == i: the usual case, no map needed
  for (size_t b = 0; b < s.bodies.size(); ++b) dense = dense && s.bodies[b].id == int(b);
  if (!dense) {
    by_id.reserve(s.bodies.size());
    for (size_t b = 0; b < s.bodies.size(); ++b) by_id.emplace(s.bodies[b].id, int(b));
  }
  for (size_t i = 0; i < n; ++i) {
    const int id = s.spheres[i].body;
    if (dense) {
      if (id >= 0 && size_t(id) < s.bodies.size()) body_index[i] = id;
    } else if (auto it = by_id.find(id); it != by_id.end()) {
      body_index[i] = it->second;
    }
  }
  return body_index;
}

Status WriteSnapshotVtp(const std::string& path, const Snapshot& s) {
  // Body of each sphere, as an index into s.bodies.
  const size_t n = s.spheres.size();
  const std::vector<int> body_index = SphereBodyIndex(s);
  for (size_t i = 0; i < n; ++i) {
    if (body_index[i] < 0) {
      return Status::InvalidArgument("cannot write " + path + ": sphere " + std::to_string(i) +
                                     " names body " + std::to_string(s.spheres[i].body) +
                                     ", which is not in the snapshot");
    }
  }
  auto body = [&](size_t i) -> const BodyState& { return s.bodies[size_t(body_index[i])]; };

  AtomicFile f(path);
  DEM_RETURN_IF_ERROR(f.Open());
  PutHeader(f, "PolyData");
  f.Put("  <PolyData>\n    <FieldData>\n");
  // TIME for readers that follow the common convention, TimeValue for VTK >= 8.2's own.
  for (const char* name : {"TIME", "TimeValue"}) {
    f.Put("      <DataArray type=\"Float64\" Name=\"");
    f.Put(name);
    f.Put("\" NumberOfTuples=\"1\" format=\"ascii\">");
    f.PutDouble(s.time);
    f.Put("</DataArray>\n");
  }
  f.Put("      <DataArray type=\"Int64\" Name=\"CYCLE\" NumberOfTuples=\"1\" format=\"ascii\">");
  f.PutInt(s.step);
  f.Put("</DataArray>\n    </FieldData>\n");

  f.Put("    <Piece NumberOfPoints=\"");
  f.PutInt(static_cast<long long>(n));
  f.Put("\" NumberOfVerts=\"");
  f.PutInt(static_cast<long long>(n));
  f.Put("\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n");

  f.Put("      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
  PutDoubleArray(f, "radius", 1, n, [&](size_t i, int) { return s.spheres[i].radius; });
  PutIntArray(f, "Int32", "body_id", n, [&](size_t i) { return s.spheres[i].body; });
  PutIntArray(f, "Int32", "group", n, [&](size_t i) { return body(i).group; });
  PutIntArray(f, "Int32", "template_id", n, [&](size_t i) { return body(i).template_id; });
  PutDoubleArray(f, "velocity", 3, n, [&](size_t i, int k) {
    const BodyState& b = body(i);
    const Eigen::Vector3d r = s.spheres[i].position - b.position;
    return (b.velocity + b.angular_velocity.cross(r))[k];
  });
  PutDoubleArray(f, "angular_velocity", 3, n,
                 [&](size_t i, int k) { return body(i).angular_velocity[k]; });
  PutDoubleArray(f, "orientation", 4, n, [&](size_t i, int k) {
    const Eigen::Quaterniond& q = body(i).orientation;
    return k == 0 ? q.w() : k == 1 ? q.x() : k == 2 ? q.y() : q.z();
  });
  f.Put("      </PointData>\n      <CellData>\n      </CellData>\n");

  f.Put("      <Points>\n");
  PutDoubleArray(f, "Points", 3, n, [&](size_t i, int k) { return s.spheres[i].position[k]; });
  f.Put("      </Points>\n      <Verts>\n");
  PutIntArray(f, "Int64", "connectivity", n, [](size_t i) { return static_cast<long long>(i); });
  PutIntArray(f, "Int64", "offsets", n, [](size_t i) { return static_cast<long long>(i + 1); });
  f.Put("      </Verts>\n    </Piece>\n  </PolyData>\n</VTKFile>\n");
  return f.Commit();
}

Status WriteBodiesCsv(const std::string& path, const Snapshot& s) {
  AtomicFile f(path);
  DEM_RETURN_IF_ERROR(f.Open());
  f.Put(
      "id,template,group,mass_kg,x_m,y_m,z_m,qw,qx,qy,qz,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,"
      "wz_rad_s,scale\n");
  for (const BodyState& b : s.bodies) {
    f.PutInt(b.id);
    f.Put(',');
    f.PutInt(b.template_id);
    f.Put(',');
    f.PutInt(b.group);
    const double values[] = {b.mass,
                             b.position.x(),
                             b.position.y(),
                             b.position.z(),
                             b.orientation.w(),
                             b.orientation.x(),
                             b.orientation.y(),
                             b.orientation.z(),
                             b.velocity.x(),
                             b.velocity.y(),
                             b.velocity.z(),
                             b.angular_velocity.x(),
                             b.angular_velocity.y(),
                             b.angular_velocity.z()};
    for (double v : values) {
      f.Put(',');
      f.PutDouble(v);
    }
    f.Put(',');
    f.PutDouble(b.scale);
    f.Put('\n');
  }
  return f.Commit();
}

Status WritePvd(const std::string& path, const std::vector<PvdEntry>& entries) {
  AtomicFile f(path);
  DEM_RETURN_IF_ERROR(f.Open());
  PutHeader(f, "Collection");
  f.Put("  <Collection>\n");
  for (const PvdEntry& e : entries) {
    f.Put("    <DataSet timestep=\"");
    f.PutDouble(e.time);
    f.Put("\" group=\"\" part=\"");
    f.PutInt(e.part);
    f.Put("\" file=\"");
    f.Put(XmlEscape(e.file));
    f.Put("\"/>\n");
  }
  f.Put("  </Collection>\n</VTKFile>\n");
  return f.Commit();
}

Status WriteWallsVtp(const std::string& path, const std::vector<Wall>& walls,
                     const std::vector<WallPrimitive>& prims,
                     const std::vector<Vec3>& wall_offsets, const std::vector<bool>& active,
                     double plane_half_size) {
  auto invalid = [&](const std::string& why) {
    return Status::InvalidArgument("cannot write " + path + ": " + why);
  };
  if (wall_offsets.size() != walls.size()) {
    return invalid(std::to_string(wall_offsets.size()) + " wall offsets for " +
                   std::to_string(walls.size()) + " walls");
  }
  if (active.size() != walls.size()) {
    return invalid(std::to_string(active.size()) + " active flags for " +
                   std::to_string(walls.size()) + " walls");
  }
  // Polygons: points (flattened), vertex count, wall id, kind.
  std::vector<Vec3> points;
  std::vector<int> sizes, wall_ids, kinds;
  for (size_t w = 0; w < walls.size(); ++w) {
    const Wall& wall = walls[w];
    if (wall.first_primitive < 0 || wall.num_primitives < 0 ||
        size_t(wall.first_primitive) + size_t(wall.num_primitives) > prims.size()) {
      return invalid("wall " + std::to_string(w) + " (" + wall.name + ") has primitives [" +
                     std::to_string(wall.first_primitive) + ", " +
                     std::to_string(wall.first_primitive + wall.num_primitives) +
                     ") outside the " + std::to_string(prims.size()) + " given");
    }
    if (!active[w]) continue;
    const Vec3 off = wall_offsets[w];
    for (int k = 0; k < wall.num_primitives; ++k) {
      const WallPrimitive& p = prims[size_t(wall.first_primitive + k)];
      switch (p.kind) {
        case PrimitiveKind::kPlane: {
          Vec3 u, v;
          TangentBasis(p.n, &u, &v);
          const double h = plane_half_size;
          const Vec3 c = p.a + off;
          points.push_back(c - h * u - h * v);
          points.push_back(c + h * u - h * v);
          points.push_back(c + h * u + h * v);
          points.push_back(c - h * u + h * v);
          sizes.push_back(4);
          break;
        }
        case PrimitiveKind::kRectangle: {
          const Vec3 c = p.a + off;
          points.push_back(c - p.b - p.c);
          points.push_back(c + p.b - p.c);
          points.push_back(c + p.b + p.c);
          points.push_back(c - p.b + p.c);
          sizes.push_back(4);
          break;
        }
        case PrimitiveKind::kTriangle:
          points.push_back(p.a + off);
          points.push_back(p.b + off);
          points.push_back(p.c + off);
          sizes.push_back(3);
          break;
      }
      wall_ids.push_back(int(w));
      kinds.push_back(int(p.kind));
    }
  }

  AtomicFile f(path);
  DEM_RETURN_IF_ERROR(f.Open());
  PutHeader(f, "PolyData");
  f.Put("  <PolyData>\n    <Piece NumberOfPoints=\"");
  f.PutInt(static_cast<long long>(points.size()));
  f.Put("\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"");
  f.PutInt(static_cast<long long>(sizes.size()));
  f.Put("\">\n      <PointData>\n      </PointData>\n      <CellData Scalars=\"wall_id\">\n");
  PutIntArray(f, "Int32", "wall_id", wall_ids.size(), [&](size_t i) { return wall_ids[i]; });
  PutIntArray(f, "Int32", "kind", kinds.size(), [&](size_t i) { return kinds[i]; });
  f.Put("      </CellData>\n      <Points>\n");
  PutDoubleArray(f, "Points", 3, points.size(), [&](size_t i, int k) {
    return k == 0 ? points[i].x : k == 1 ? points[i].y : points[i].z;
  });
  f.Put("      </Points>\n      <Polys>\n");
  PutIntArray(f, "Int64", "connectivity", points.size(),
              [](size_t i) { return static_cast<long long>(i); });
  std::vector<long long> offsets(sizes.size());
  long long end = 0;
  for (size_t i = 0; i < sizes.size(); ++i) offsets[i] = end += sizes[i];
  PutIntArray(f, "Int64", "offsets", offsets.size(), [&](size_t i) { return offsets[i]; });
  f.Put("      </Polys>\n    </Piece>\n  </PolyData>\n</VTKFile>\n");
  return f.Commit();
}

}  // namespace dem
