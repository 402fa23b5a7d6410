#include "client/format.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "client/report/svg_chart.h"
#include "model/result_scalars.h"
#include "model/states.h"

namespace dem::cli {

using report::Fmt;

std::string StateName(v1::JobState s) {
  // JobState's values are CaseState's (model/states.h), with one spelling each.
  if (s < v1::JOB_STATE_QUEUED || s > v1::JOB_STATE_CANCELLED) return "unknown";
  return Name(static_cast<CaseState>(s));
}

bool StateFromName(const std::string& name, v1::JobState* s) {
  CaseState c;
  if (!ParseCaseState(name, &c)) return false;
  *s = static_cast<v1::JobState>(c);
  return true;
}

std::string SceneValues(const v1::CaseSpec& s) {
  // In field order (the map's own order is not fixed).
  std::vector<std::pair<std::string, std::string>> v(s.scene().values().begin(),
                                                     s.scene().values().end());
  std::sort(v.begin(), v.end());
  std::string out;
  for (const auto& [field, value] : v)
    out += (out.empty() ? "" : " ") + field + "=" + (value.size() > 40 ? value.substr(0, 37) + "..." : value);
  return out;
}

std::string Describe(const v1::CaseSpec& s) {
  if (s.has_scene()) {
    std::string out = "scene " + (s.scene().name().empty() ? std::string("(unnamed)")
                                                            : "\"" + s.scene().name() + "\"");
    const int n = s.scene().files_size();
    if (n > 0) out += " (" + std::to_string(n) + (n == 1 ? " file)" : " files)");
    if (!s.scene().values().empty()) out += ", " + SceneValues(s);
    return out;
  }
  std::string out = Fmt("%g deg / ", s.slope_deg()) + Fmt("%g %% stone, replicate ", s.stone_pct()) +
                    std::to_string(s.replicate()) + ", preset " + s.preset();
  if (s.has_seed()) out += ", seed " + std::to_string(s.seed());
  return out;
}

std::string HumanDuration(double s) {
  if (!(s >= 0) || !std::isfinite(s)) return "?";
  if (s < 90) return Fmt("%.0f s", s);
  if (s < 5400) return Fmt("%.0f min", s / 60);
  return Fmt("%.1f h", s / 3600);
}

std::string ProgressBar(const v1::Progress& p, int width) {
  const double pct = std::clamp(p.percent(), 0.0, 100.0);
  const int filled = static_cast<int>(std::lround(pct / 100 * width));
  std::string bar = "[" + std::string(filled, '#') + std::string(width - filled, '-') + "] ";
  bar += Fmt("%3.0f %% ", pct) + (p.phase().empty() ? "starting" : p.phase());
  if (p.phase() == Name(Phase::kRunning)) {
    bar += Fmt(" t=%.2f s", p.sim_time_s());
    if (p.phase_cap_s() > 0) bar += Fmt(" of <= %g s", p.phase_cap_s());
  }
  if (p.mass_arrived_kg() > 0) bar += Fmt(", %.1f kg on the plate", p.mass_arrived_kg());
  if (p.eta_s() > 0) bar += ", ETA <= " + HumanDuration(p.eta_s());
  return bar;
}

std::string CaseLine(const v1::Case& c) {
  char head[160];
  std::snprintf(head, sizeof head, "%-8s %-9s slope %4g  stone %5g %%  rep %d  %-8s", c.id().c_str(),
                StateName(c.state()).c_str(), c.spec().slope_deg(), c.spec().stone_pct(),
                c.spec().replicate(), c.spec().preset().c_str());
  std::string out = head;
  if (c.spec().has_scene()) {
    std::snprintf(head, sizeof head, "%-8s %-9s ", c.id().c_str(), StateName(c.state()).c_str());
    out = head + Describe(c.spec());
  }
  if (c.state() == v1::JOB_STATE_RUNNING) {
    out += "  " + ProgressBar(c.progress(), 20);
    if (c.cancel_requested()) out += " (stopping)";
  } else if (!c.error().empty() && c.state() != v1::JOB_STATE_SUCCEEDED) {
    out += "  " + c.error();
  } else if (c.state() == v1::JOB_STATE_QUEUED && c.attempts() > 0) {
    out += "  (attempt " + std::to_string(c.attempts() + 1) + " next)";
  }
  return out;
}

std::string SweepLine(const v1::Sweep& s) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "%-6s %-9s %d cases: %d succeeded, %d running, %d queued, %d failed, %d cancelled",
                s.id().c_str(), StateName(s.state()).c_str(), s.total(), s.succeeded(),
                s.running(), s.queued(), s.failed(), s.cancelled());
  std::string out = buf;
  if (!s.spec().name().empty()) out += "  \"" + s.spec().name() + "\"";
  return out;
}

std::vector<std::string> ScalarColumns() {
  std::vector<std::string> cols = {"stop_reason", "settle_reason"};
  for (const ResultScalar& s : ResultScalars()) cols.push_back(s.name);
  return cols;
}

double ScalarOf(const v1::DepositResult& r, const std::string& name) {
  if (auto it = r.scalars().find(name); it != r.scalars().end()) return it->second;
  // A result stored before its scalar had a map entry: the message's own field, if any.
  const google::protobuf::FieldDescriptor* f = r.GetDescriptor()->FindFieldByName(name);
  if (f != nullptr && !f->is_repeated() &&
      f->cpp_type() == google::protobuf::FieldDescriptor::CPPTYPE_DOUBLE)
    return r.GetReflection()->GetDouble(r, f);
  return std::nan("");
}

std::string ScalarValue(const v1::DepositResult& r, const std::string& column) {
  if (column == "stop_reason") return r.stop_reason();
  if (column == "settle_reason") return r.settle_reason();
  const double v = ScalarOf(r, column);
  return std::isfinite(v) ? Fmt("%.10g", v) : "";
}

std::string DepositTable(const v1::DepositResult& r) {
  std::string out;
  for (const ResultScalar& s : ResultScalars()) {
    if (!s.summary) continue;
    const double v = ScalarOf(r, s.name);
    char buf[160];
    if (std::isfinite(v)) {
      std::snprintf(buf, sizeof buf, "  %-42s %10.4g %s\n", s.label, v, s.unit);
    } else {
      std::snprintf(buf, sizeof buf, "  %-42s %10s\n", s.label, "-");
    }
    out += buf;
  }
  out += "  stop reason: " + r.stop_reason() + " (settling: " + r.settle_reason() + ")\n";
  return out;
}

std::string SceneTable(const v1::DepositResult& r) {
  std::vector<std::pair<std::string, double>> v(r.scalars().begin(), r.scalars().end());
  std::sort(v.begin(), v.end());
  std::string out;
  for (const auto& [name, value] : v) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "  %-42s %14.6g\n", name.c_str(), value);
    out += buf;
  }
  out += "  stop reason: " + r.stop_reason() +
         (r.settle_reason().empty() ? "" : " (settling: " + r.settle_reason() + ")") + "\n";
  return out;
}

std::string ToJson(const google::protobuf::Message& m) {
  google::protobuf::util::JsonPrintOptions o;
  o.preserve_proto_field_names = true;
  o.always_print_primitive_fields = true;
  o.add_whitespace = true;
  std::string out;
  (void)google::protobuf::util::MessageToJsonString(m, &out, o);
  return out;
}

std::string ToJsonWithId(const google::protobuf::Message& m, const std::string& id) {
  std::string json = ToJson(m);
  const size_t brace = json.find('{');
  if (brace == std::string::npos) return json;
  const bool empty = json.find_first_not_of(" \n", brace + 1) == json.rfind('}');
  return json.substr(0, brace + 1) + "\n \"id\": \"" + id + "\"" + (empty ? "" : ",") +
         json.substr(brace + 1);
}

}  // namespace dem::cli
