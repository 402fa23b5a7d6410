// demctl submit and demctl sweep.
#include <cstdio>

#include "client/cli.h"
#include "client/commands.h"
#include "client/format.h"
#include "client/watch.h"

namespace dem::cli {

#define CONNECTION_HELP                                                                      \
  "connection: --server HOST:PORT ($DEMCTL_SERVER, default 127.0.0.1:50051), --token T\n"   \
  "            ($DEMCTL_TOKEN), --tls-ca FILE ($DEMCTL_TLS_CA: connect with TLS)\n"

#define CASE_FLAGS_HELP                                                                      \
  "  --preset NAME        paper, standard, medium, quick (default) or tiny (dem-worker presets)\n"   \
  "  --seed S             packing seed (default 1 + replicate)\n"                            \
  "  --set NAME=VALUE     override one Table 1 value or run setting, SI units, repeatable\n" \
  "                       (e.g. --set shear_modulus_pa=2e7; names as in result.json)\n"      \
  "  --key KEY            idempotency key: submitting again with it returns the first one\n" \
  "  --wait               follow the progress, then print the results\n"                     \
  "  --json               print the submitted object as JSON (with its id)\n"

const char kSubmitUsage[] =
    "usage: demctl submit --slope DEG --stone PCT [options]\n"
    "\n"
    "Queues one flume case: slope in (0, 90) degrees, stone content (coarse share of the\n"
    "mass) in [0, 100] %. Prints its id (c-N).\n"
    "\n"
    "options:\n"
    "  --slope DEG          chute slope, degrees (required)\n"
    "  --stone PCT          stone content, % (required)\n"
    "  --replicate N        replicate number, N >= 0 (default 0)\n" CASE_FLAGS_HELP
    "\n" CONNECTION_HELP;

const char kSweepUsage[] =
    "usage: demctl sweep --slopes LIST --stones LIST [--replicates N] [options]\n"
    "\n"
    "Queues every slope x stone content x replicate as one sweep, e.g.\n"
    "  demctl sweep --slopes 30,45,65 --stones 0,30,50,70 --replicates 3\n"
    "Prints its id (s-N).\n"
    "\n"
    "options:\n"
    "  --slopes LIST        comma-separated slopes, degrees (required)\n"
    "  --stones LIST        comma-separated stone contents, % (required)\n"
    "  --replicates N       replicates per (slope, stone) pair, 1-100 (default 1)\n"
    "  --name TEXT          a name for the sweep\n"
    "  --label KEY=VALUE    a label, repeatable\n" CASE_FLAGS_HELP "\n" CONNECTION_HELP;

namespace {

// Preset, seed and --set overrides into `spec`; "" or the error.
std::string ReadCaseFlags(const Args& a, v1::CaseSpec* spec) {
  // Without --preset the field stays empty and demd applies its default (and stores it).
  if (a.Has("preset")) spec->set_preset(a.Get("preset"));
  std::string err;
  if (a.Has("seed")) {
    long seed = 0;
    if (!ParseInt("--seed", a.Get("seed"), 0, (1L << 62), &seed, &err)) return err;
    spec->set_seed(seed);
  }
  const google::protobuf::Descriptor* d = v1::FlumeOverrides::descriptor();
  for (const std::string& kv : a.GetAll("set")) {
    const size_t eq = kv.find('=');
    if (eq == std::string::npos) return "--set expects NAME=VALUE, got '" + kv + "'";
    const std::string name = kv.substr(0, eq);
    const google::protobuf::FieldDescriptor* f = d->FindFieldByName(name);
    if (f == nullptr) {
      std::string names;
      for (int i = 0; i < d->field_count(); ++i) names += (i ? ", " : "") + d->field(i)->name();
      return "--set: unknown name '" + name + "'; known: " + names;
    }
    double v = 0;
    if (!ParseDouble("--set " + name, kv.substr(eq + 1), &v, &err)) return err;
    spec->mutable_overrides()->GetReflection()->SetDouble(spec->mutable_overrides(), f, v);
  }
  return "";
}

}  // namespace

int Submit(const std::vector<std::string>& argv) {
  Args a(argv, {"wait", "json"});
  if (a.Has("help")) return std::fputs(kSubmitUsage, stdout), kOk;
  std::string err = a.error();
  if (err.empty()) {
    const std::string unknown =
        UnknownFlag(a, {"slope", "stone", "replicate", "preset", "seed", "set", "key"});
    if (!unknown.empty()) err = "unknown option " + unknown;
  }
  if (err.empty() && !a.positional().empty()) err = "unexpected argument " + a.positional()[0];
  if (err.empty() && (!a.Has("slope") || !a.Has("stone"))) err = "--slope and --stone are required";
  v1::SubmitCaseRequest req;
  double slope = 0, stone = 0;
  long replicate = 0;
  if (err.empty()) {
    ParseDouble("--slope", a.Get("slope"), &slope, &err) &&
        ParseDouble("--stone", a.Get("stone"), &stone, &err) &&
        ParseInt("--replicate", a.Get("replicate", "0"), 0, 1000000, &replicate, &err);
  }
  if (err.empty()) err = ReadCaseFlags(a, req.mutable_spec());
  if (!err.empty()) return UsageError("submit", err, kSubmitUsage);
  req.mutable_spec()->set_slope_deg(slope);
  req.mutable_spec()->set_stone_pct(stone);
  req.mutable_spec()->set_replicate(static_cast<int>(replicate));
  req.set_idempotency_key(a.Get("key"));

  Connection c;
  if (std::string e = Connect(a, &c); !e.empty()) return UsageError("submit", e, kSubmitUsage);
  v1::SubmitCaseResponse resp;
  const grpc::Status s = c.jobs->SubmitCase(c.Context().get(), req, &resp);
  if (!s.ok()) return RpcError("submit", s, c);
  if (a.Has("json")) {
    std::printf("%s\n", ToJson(resp.case_()).c_str());
  } else {
    std::printf("%s %s: %s\n", resp.case_().id().c_str(),
                resp.existed() ? "already submitted (same --key)" : "queued",
                Describe(resp.case_().spec()).c_str());
  }
  std::fflush(stdout);
  if (!a.Has("wait")) return kOk;
  const int outcome = Follow(c, resp.case_().id());
  if (outcome != kOk) return outcome;
  return PrintCaseResult(c, resp.case_().id(), a.Has("json"));
}

int SubmitSweep(const std::vector<std::string>& argv) {
  Args a(argv, {"wait", "json"});
  if (a.Has("help")) return std::fputs(kSweepUsage, stdout), kOk;
  std::string err = a.error();
  if (err.empty()) {
    const std::string unknown = UnknownFlag(a,
        {"slopes", "stones", "replicates", "name", "label", "preset", "seed", "set", "key"});
    if (!unknown.empty()) err = "unknown option " + unknown;
  }
  if (err.empty() && !a.positional().empty()) err = "unexpected argument " + a.positional()[0];
  if (err.empty() && (!a.Has("slopes") || !a.Has("stones")))
    err = "--slopes and --stones are required";
  std::vector<double> slopes, stones;
  long replicates = 1;
  v1::SubmitSweepRequest req;
  if (err.empty()) {
    ParseDoubles("--slopes", a.Get("slopes"), &slopes, &err) &&
        ParseDoubles("--stones", a.Get("stones"), &stones, &err) &&
        ParseInt("--replicates", a.Get("replicates", "1"), 1, 100, &replicates, &err);
  }
  if (err.empty()) err = ReadCaseFlags(a, req.mutable_spec()->mutable_base());
  for (const std::string& kv : a.GetAll("label")) {
    const size_t eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) {
      err = "--label expects KEY=VALUE, got '" + kv + "'";
      break;
    }
    (*req.mutable_spec()->mutable_labels())[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  if (!err.empty()) return UsageError("sweep", err, kSweepUsage);
  for (double s : slopes) req.mutable_spec()->add_slopes_deg(s);
  for (double s : stones) req.mutable_spec()->add_stone_pcts(s);
  req.mutable_spec()->set_replicates(static_cast<int>(replicates));
  req.mutable_spec()->set_name(a.Get("name"));
  req.set_idempotency_key(a.Get("key"));

  Connection c;
  if (std::string e = Connect(a, &c); !e.empty()) return UsageError("sweep", e, kSweepUsage);
  v1::SubmitSweepResponse resp;
  const grpc::Status s = c.jobs->SubmitSweep(c.Context().get(), req, &resp);
  if (!s.ok()) return RpcError("sweep", s, c);
  if (a.Has("json")) {
    std::printf("%s\n", ToJsonWithId(resp, resp.sweep().id()).c_str());
  } else {
    std::printf("%s %s: %d cases (%s .. %s), preset %s\n", resp.sweep().id().c_str(),
                resp.existed() ? "already submitted (same --key)" : "queued",
                resp.case_ids_size(), resp.case_ids(0).c_str(),
                resp.case_ids(resp.case_ids_size() - 1).c_str(),
                resp.sweep().spec().base().preset().c_str());
  }
  std::fflush(stdout);
  if (!a.Has("wait")) return kOk;
  const int outcome = Follow(c, resp.sweep().id());
  std::vector<std::string> results_args = {resp.sweep().id()};
  if (a.Has("json")) results_args.push_back("--json");
  results_args.push_back("--server=" + c.server);
  if (!c.token.empty()) results_args.push_back("--token=" + c.token);
  if (a.Has("tls-ca")) results_args.push_back("--tls-ca=" + a.Get("tls-ca"));
  const int printed = Results(results_args);
  return outcome != kOk ? outcome : printed;
}

}  // namespace dem::cli
