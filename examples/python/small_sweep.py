#!/usr/bin/env python3
"""A small sweep end to end through demd with the Python client (docs/python-client.md):
submit slopes x stone contents, follow it live, print each case's deposit scalars and the
sweep's means, and download every case's result.json.

    PYTHONPATH=build/python python3 examples/python/small_sweep.py \
        --server 127.0.0.1:50051 --slopes 45 --stones 0,30 --preset tiny --out sweep-out

A demd with a worker must be running (e.g. `demd --local-workers 1`). Exit status 0 when
every case succeeded, 1 when some did not, 2 on a bad argument or a refused call.
"""
import argparse
import os
import sys

import demsvc


def numbers(text):
    return [float(v) for v in text.split(",") if v.strip()]


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--server", default=None, help="host:port (default $DEMCTL_SERVER or 127.0.0.1:50051)")
    p.add_argument("--token", default=None, help="bearer token (default $DEMCTL_TOKEN)")
    p.add_argument("--tls-ca", default=None, help="PEM roots: connect with TLS, trusting these")
    p.add_argument("--slopes", type=numbers, default=[45.0], help="degrees, comma-separated")
    p.add_argument("--stones", type=numbers, default=[0.0, 30.0], help="%%, comma-separated")
    p.add_argument("--replicates", type=int, default=1)
    p.add_argument("--preset", default="tiny")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="a flume parameter on top of the preset (docs/flume.md); repeatable")
    p.add_argument("--out", default="sweep-out", help="folder for the cases' result.json")
    a = p.parse_args()
    overrides = {}
    for item in a.set:
        name, sep, value = item.partition("=")
        if not sep:
            p.error("--set %s: expected NAME=VALUE" % item)
        try:
            overrides[name] = float(value)
        except ValueError:
            p.error("--set %s: %r is not a number" % (name, value))

    try:
        with demsvc.Client(a.server, token=a.token, tls=a.tls_ca is not None,
                           ca_file=a.tls_ca) as c:
            sub = c.submit_sweep(a.slopes, a.stones, replicates=a.replicates, preset=a.preset,
                                 overrides=overrides, name="small_sweep.py")
            sweep_id = sub["sweep"]["id"]
            print("sweep %s: %d cases" % (sweep_id, len(sub["case_ids"])), flush=True)

            def show(event):
                case = event["case"]
                if case is None:
                    return
                prog = case["progress"] or {}
                print("  %s %-9s %-9s t=%.2f s  %3.0f %%" % (
                    case["id"], case["state"], prog.get("phase", ""), prog.get("sim_time_s", 0),
                    prog.get("percent", 0)), flush=True)

            final = c.watch(sweep_id, show)
            print("sweep %s %s: %d succeeded, %d failed, %d cancelled" % (
                sweep_id, final["state"], final["succeeded"], final["failed"],
                final["cancelled"]))
            os.makedirs(a.out, exist_ok=True)
            print("%-8s %6s %6s %9s %9s %9s" % ("case", "slope", "stone", "runout_m", "area_m2",
                                               "angle_deg"))
            for case in c.cases(sweep_id=sweep_id):
                spec = case["spec"]
                if case["state"] != "succeeded":
                    print("%-8s %6g %6g %s: %s" % (case["id"], spec["slope_deg"],
                                                   spec["stone_pct"], case["state"],
                                                   case["error"]))
                    continue
                s = c.result(case["id"])["result"]["scalars"]
                print("%-8s %6g %6g %9.3f %9.3f %9.2f" % (
                    case["id"], spec["slope_deg"], spec["stone_pct"], s["runout_m"],
                    s["area_m2"], s["angle_mean_deg"]))
                c.download(case["id"], "result.json",
                           os.path.join(a.out, "%s.result.json" % case["id"]))
            stats = c.sweep_stats(sweep_id)
            print("replicate means over %d cases:" % stats["cases_used"])
            for g in stats["groups"]:
                print("  slope %g, stone %g %%: runout %.3f +- %.3f m (%d replicates)" % (
                    g["slope_deg"], g["stone_pct"], g["mean"]["runout_m"], g["std"]["runout_m"],
                    g["replicates"]))
            return 0 if final["succeeded"] == final["total"] else 1
    except demsvc.DemError as e:
        print("small_sweep.py: %s" % e, file=sys.stderr)
        return 2
    except ValueError as e:
        print("small_sweep.py: %s" % e, file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
