#include "worker/scene/body_import.h"

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <string_view>

#include "model/limits.h"
#include "model/text.h"

namespace dem::scene {
namespace {

constexpr size_t kMaxLine = 4096;     // bytes; a row of 18 numbers at 17 digits is under 450
constexpr size_t kMaxScales = 10000;  // distinct values of the scale column

enum Column {
  kTemplate, kX, kY, kZ, kQw, kQx, kQy, kQz, kVx, kVy, kVz, kWx, kWy, kWz, kScale, kGroup, kMass,
  kId, kNumColumns
};
constexpr std::array<const char*, kNumColumns> kNames = {
    "template", "x_m",    "y_m",    "z_m",      "qw",       "qx",       "qy",    "qz",     "vx_m_s",
    "vy_m_s",   "vz_m_s", "wx_rad_s", "wy_rad_s", "wz_rad_s", "scale", "group",  "mass_kg", "id"};

std::vector<std::string_view> Split(std::string_view line) {
  std::vector<std::string_view> out;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    std::string_view f = line.substr(start, comma == std::string_view::npos ? line.npos
                                                                            : comma - start);
    while (!f.empty() && (f.front() == ' ' || f.front() == '\t')) f.remove_prefix(1);
    while (!f.empty() && (f.back() == ' ' || f.back() == '\t')) f.remove_suffix(1);
    out.push_back(f);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

bool ParseDouble(std::string_view s, double* v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), *v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(*v);
}

bool ParseLong(std::string_view s, long* v) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), *v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// Lines of a file, read in blocks: each at most kMaxLine bytes, without NUL bytes.
class LineReader {
 public:
  enum Got { kLine, kEnd, kTooLong, kNul };
  explicit LineReader(FILE* f) : f_(f), block_(1 << 20) {}
  Got Next(std::string* line) {
    line->clear();
    while (true) {
      if (pos_ == len_) {
        len_ = std::fread(block_.data(), 1, block_.size(), f_);
        pos_ = 0;
        if (len_ == 0) return line->empty() && !partial_ ? kEnd : Done(line);
      }
      const char* start = block_.data() + pos_;
      const void* nl = std::memchr(start, '\n', len_ - pos_);
      const size_t take = nl ? static_cast<const char*>(nl) - start : len_ - pos_;
      if (line->size() + take > kMaxLine) return kTooLong;
      if (std::memchr(start, '\0', take) != nullptr) return kNul;
      line->append(start, take);
      pos_ += take;
      partial_ = true;
      if (nl) {
        ++pos_;
        return Done(line);
      }
    }
  }

 private:
  Got Done(std::string* line) {
    partial_ = false;
    if (!line->empty() && line->back() == '\r') line->pop_back();
    return kLine;
  }
  FILE* f_;
  std::vector<char> block_;
  size_t pos_ = 0, len_ = 0;
  bool partial_ = false;
};

struct FileCloser {
  void operator()(FILE* f) const { std::fclose(f); }
};

}  // namespace

Result<std::vector<BodyInit>> ImportBodies(const Scene& scene, const InsertionBlock& b,
                                           const std::string& where,
                                           const TemplateOf& template_of,
                                           const Simulation& sim) {
  // The file as the scene names it (relative to the scene's directory).
  std::string given = b.file;
  if (!scene.base_dir.empty() && given.rfind(scene.base_dir, 0) == 0)
    given = given.substr(scene.base_dir.size());
  const std::string shown = Utf8Clean(given, 256);
  // A regular file only: a device or a pipe (/dev/stdin) could block or never end.
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(b.file, ec);
  if (std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
    return Status::InvalidArgument(where + ": " + shown + ": not a regular file");
  std::unique_ptr<FILE, FileCloser> f(std::fopen(b.file.c_str(), "rb"));
  if (!f) {
    const std::string why = std::strerror(errno);
    return errno == ENOENT ? Status::NotFound(where + ": " + shown + ": no such file")
                           : Status::IoError(where + ": " + shown + ": cannot open: " + why);
  }
  LineReader lines(f.get());
  long line_no = 0;
  Status bad = Status::Ok();
  // The next line without its line break; false at the end of the file or on a bad line.
  auto next = [&](std::string* line) -> bool {
    const LineReader::Got got = lines.Next(line);
    if (got == LineReader::kEnd) return false;
    ++line_no;
    if (got == LineReader::kLine) return true;
    bad = Status::InvalidArgument(where + ": " + shown + " line " + std::to_string(line_no) +
                                  (got == LineReader::kTooLong
                                       ? ": longer than " + std::to_string(kMaxLine) + " bytes"
                                       : ": holds a NUL byte (not a text file?)"));
    return false;
  };
  auto at = [&](const std::string& what) {
    return Status::InvalidArgument(where + ": " + shown + " line " + std::to_string(line_no) +
                                   ": " + what);
  };

  std::string line;
  if (!next(&line)) {
    if (!bad.ok()) return bad;
    return Status::InvalidArgument(where + ": " + shown + ": empty file (a header is required)");
  }
  if (line.find('"') != std::string::npos) return at("quoted fields are not supported");
  std::array<int, kNumColumns> col;
  col.fill(-1);
  const std::vector<std::string_view> header = Split(line);
  for (size_t k = 0; k < header.size(); ++k) {
    int c = 0;
    while (c < kNumColumns && header[k] != kNames[c]) ++c;
    if (c == kNumColumns) {
      std::string allowed;
      for (const char* n : kNames) allowed += (allowed.empty() ? "" : ", ") + std::string(n);
      return at("unknown column " + Shown(header[k]) + " (allowed: " + allowed + ")");
    }
    if (col[c] >= 0) return at("column \"" + std::string(kNames[c]) + "\" appears twice");
    col[c] = static_cast<int>(k);
  }
  for (int c : {kTemplate, kX, kY, kZ})
    if (col[c] < 0) return at("the header has no \"" + std::string(kNames[c]) + "\" column");
  // Columns that come together or not at all.
  const std::vector<std::vector<int>> sets = {{kQw, kQx, kQy, kQz}, {kVx, kVy, kVz},
                                              {kWx, kWy, kWz}};
  for (const std::vector<int>& set : sets) {
    int have = 0;
    for (int c : set) have += col[c] >= 0;
    if (have != 0 && have != static_cast<int>(set.size())) {
      std::string names;
      for (int c : set) names += (names.empty() ? "" : ", ") + std::string(kNames[c]);
      return at("give all of " + names + " or none");
    }
  }

  std::map<std::string, int, std::less<>> by_name;
  for (size_t i = 0; i < scene.templates.size(); ++i)
    by_name[scene.templates[i].shape.name] = static_cast<int>(i);
  std::vector<BodyInit> bodies;
  std::set<double> scales;
  double spheres = 0;
  while (next(&line)) {
    if (line.empty()) continue;
    const std::vector<std::string_view> fields = Split(line);
    if (fields.size() != header.size())
      return at(std::to_string(fields.size()) + " fields, the header has " +
                std::to_string(header.size()));
    std::array<double, kNumColumns> v{};
    for (int c = kX; c <= kMass; ++c) {
      if (col[c] < 0 || c == kGroup) continue;
      if (!ParseDouble(fields[col[c]], &v[c]))
        return at(std::string(kNames[c]) + ": not a finite number: " + Shown(fields[col[c]]));
    }
    // The template: an index into the scene's templates, or a name.
    const std::string_view t = fields[col[kTemplate]];
    long index = -1;
    int ti = -1;
    if (ParseLong(t, &index)) {
      if (index < 0 || index >= static_cast<long>(scene.templates.size()))
        return at("template " + std::string(t) + " is not an index of the scene's " +
                  std::to_string(scene.templates.size()) + " templates");
      ti = static_cast<int>(index);
    } else if (auto it = by_name.find(t); it != by_name.end()) {
      ti = it->second;
    } else {
      std::string list;
      for (const TemplateSpec& s : scene.templates) list += (list.empty() ? "" : ", ") + s.shape.name;
      return at("unknown template " + Shown(t) + " (defined: " + list + ")");
    }
    double scale = 1.0;
    if (col[kScale] >= 0) {
      if (!(v[kScale] >= 1e-3 && v[kScale] <= 1e3))
        return at("scale: must be in [0.001, 1000], got " + ShortNumber(v[kScale]));
      scale = v[kScale];
      scales.insert(scale);
      if (scales.size() > kMaxScales)
        return at("more than " + std::to_string(kMaxScales) +
                  " distinct scales (one template each); round them, e.g. to 0.5 %");
    }
    Result<int> engine_template = template_of(ti, scale);
    if (!engine_template.ok()) return at(engine_template.status().message());
    BodyInit body;
    body.template_id = *engine_template;
    body.material = scene.FindMaterial(scene.templates[ti].material);
    const PreparedClump& pc = sim.prepared_template(body.template_id);
    if (col[kMass] >= 0 && !(std::abs(v[kMass] - pc.props.mass) <= 1e-6 * pc.props.mass))
      return at("mass_kg " + ShortNumber(v[kMass]) + " is not template \"" +
                scene.templates[ti].shape.name + "\"'s " + ShortNumber(pc.props.mass) +
                " kg at this scene's density: the file was made with another template or "
                "material");
    body.group = b.group;
    if (col[kGroup] >= 0 && !b.group_set) {
      long g = -1;
      if (!ParseLong(fields[col[kGroup]], &g) || g < 0 || g > 1000)
        return at("group: must be an integer in [0, 1000], got " + Shown(fields[col[kGroup]]));
      body.group = static_cast<int>(g);
    }
    body.position = Eigen::Vector3d(v[kX], v[kY], v[kZ]) + b.translate;
    if (col[kQw] >= 0) {
      Eigen::Quaterniond q(v[kQw], v[kQx], v[kQy], v[kQz]);
      const double norm = q.norm();
      if (!(std::abs(norm - 1.0) <= 1e-6))
        return at("qw, qx, qy, qz: not a unit quaternion (norm " + ShortNumber(norm) + ")");
      q.normalize();
      body.orientation = q;
    }
    if (b.keep_velocities && col[kVx] >= 0) body.velocity = {v[kVx], v[kVy], v[kVz]};
    if (b.keep_velocities && col[kWx] >= 0) body.angular_velocity = {v[kWx], v[kWy], v[kWz]};
    spheres += static_cast<double>(pc.radii.size());
    if (spheres > kMaxSpheres)
      return at("past " + ShortNumber(kMaxSpheres) + " spheres (about " +
                ShortNumber(kMaxSpheres * kBytesPerSphere / 1e9) + " GB of memory)");
    bodies.push_back(body);
  }
  if (!bad.ok()) return bad;
  if (std::ferror(f.get()))
    return Status::IoError(where + ": " + shown + ": read failed");
  if (bodies.empty()) return Status::InvalidArgument(where + ": " + shown + ": no bodies");
  return bodies;
}

Result<std::vector<BodyInit>> ReadBodiesFile(const Scene& scene, const std::string& path,
                                             Simulation* sim) {
  for (const Material& m : scene.materials) sim->AddMaterial(m);
  std::vector<int> ids;
  for (const TemplateSpec& t : scene.templates) {
    Result<int> id = sim->AddTemplate(t.shape, scene.FindMaterial(t.material));
    if (!id.ok()) return id.status().WithPrefix(scene.source + ": templates (" + t.shape.name + ")");
    ids.push_back(*id);
  }
  std::map<std::pair<int, double>, int> scaled;
  const TemplateOf template_of = [&](int index, double scale) -> Result<int> {
    if (scale == 1.0) return ids[index];
    const auto key = std::make_pair(index, scale);
    if (auto it = scaled.find(key); it != scaled.end()) return it->second;
    Result<int> id = sim->AddScaledTemplate(ids[index], scale);
    if (id.ok()) scaled[key] = *id;
    return id;
  };
  InsertionBlock b;
  b.file = path;
  return ImportBodies(scene, b, "repose", template_of, *sim);
}

}  // namespace dem::scene
