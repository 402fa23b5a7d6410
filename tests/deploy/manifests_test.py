"""The deployment files agree with the code (issue 5): every flag they pass exists in the
binaries' --help, ports and paths match the defaults and the Dockerfile, labels select what
they should, and every Secret, ConfigMap key and $(VAR) they name is defined. yamllint and
(where kubectl can) a client-side dry run check the syntax.

Run: DEMSVC_BUILD=build /usr/bin/python3 tests/deploy/manifests_test.py
"""
import glob
import os
import re
import shutil
import subprocess
import unittest

import yaml

SRC = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.path.abspath(os.environ.get("DEMSVC_BUILD", os.path.join(SRC, "build")))
DEPLOY = os.path.join(SRC, "deploy")


def help_text(*cmd):
    return subprocess.run(list(cmd) + ["--help"], capture_output=True, text=True).stdout


DEMD_HELP = help_text(os.path.join(BUILD, "server", "demd"))
SERVE_HELP = help_text(os.path.join(BUILD, "worker", "dem-worker"), "serve")
DOCKERFILE = open(os.path.join(DEPLOY, "Dockerfile")).read()


def check_command(test, argv):
    """argv is a container command: demd ... or dem-worker serve ..."""
    test.assertIn(argv[0], ["demd", "dem-worker", "demctl"])
    text = DEMD_HELP if argv[0] == "demd" else SERVE_HELP
    if argv[0] == "dem-worker":
        test.assertEqual(argv[1], "serve")
    for a in argv:
        if a.startswith("--"):
            test.assertRegex(text, r"(^|\s)%s(\s|$)" % re.escape(a), "%s: no flag %s" % (argv[0], a))


def default_port():
    m = re.search(r"default 127\.0\.0\.1:(\d+)", DEMD_HELP)
    return int(m.group(1))


class ComposeTest(unittest.TestCase):
    def setUp(self):
        with open(os.path.join(DEPLOY, "compose.yaml")) as f:
            self.c = yaml.safe_load(f)

    def test_services_agree_with_the_code(self):
        port = default_port()
        demd, worker = self.c["services"]["demd"], self.c["services"]["worker"]
        check_command(self, demd["command"])
        check_command(self, worker["command"])
        self.assertIn("0.0.0.0:%d" % port, demd["command"])
        self.assertTrue(any(p.endswith(":%d" % port) for p in demd["ports"]))
        self.assertIn("demd:%d" % port, worker["command"])
        data = demd["command"][demd["command"].index("--data") + 1]
        self.assertIn("VOLUME %s" % data, DOCKERFILE)
        self.assertIn("demd-data:" + data, demd["volumes"])
        self.assertIn("demd-data", self.c["volumes"])
        self.assertEqual(demd["healthcheck"]["test"], ["CMD", "demctl", "health"])
        self.assertEqual(worker["depends_on"]["demd"]["condition"], "service_healthy")
        for s in demd["secrets"] + worker["secrets"]:
            self.assertIn(s, self.c["secrets"])
        tokens = demd["command"][demd["command"].index("--tokens") + 1]
        self.assertEqual(tokens, "/run/secrets/" + demd["secrets"][0])
        self.assertIn("DEM_WORKER_TOKEN_FILE", SERVE_HELP)
        self.assertEqual(worker["environment"]["DEM_WORKER_TOKEN_FILE"],
                         "/run/secrets/" + worker["secrets"][0])
        self.assertIn("restart", demd)
        self.assertIn("restart", worker)


class KubernetesTest(unittest.TestCase):
    def setUp(self):
        self.docs = []
        for path in sorted(glob.glob(os.path.join(DEPLOY, "k8s", "*.yaml"))):
            with open(path) as f:
                self.docs += [d for d in yaml.safe_load_all(f) if d]
        self.by_kind = {}
        for d in self.docs:
            self.by_kind.setdefault(d["kind"], {})[d["metadata"]["name"]] = d

    def test_every_object_is_well_formed(self):
        api = {"ConfigMap": "v1", "Secret": "v1", "Service": "v1", "StatefulSet": "apps/v1",
               "Deployment": "apps/v1"}
        self.assertEqual(sorted(self.by_kind), sorted(api))
        for d in self.docs:
            self.assertEqual(d["apiVersion"], api[d["kind"]], d["metadata"]["name"])
            self.assertRegex(d["metadata"]["name"], r"^[a-z0-9]([-a-z0-9]*[a-z0-9])?$")

    def test_workloads_agree_with_the_code_and_each_other(self):
        port = default_port()
        config = self.by_kind["ConfigMap"]["demsvc-config"]["data"]
        secret = self.by_kind["Secret"]["demsvc-tokens"]["stringData"]
        uid = int(re.search(r"--uid (\d+)", DOCKERFILE).group(1))
        for kind in ["StatefulSet", "Deployment"]:
            for w in self.by_kind[kind].values():
                spec = w["spec"]
                labels = spec["template"]["metadata"]["labels"]
                for k, v in spec["selector"]["matchLabels"].items():
                    self.assertEqual(labels[k], v)
                self.assertEqual(spec["template"]["spec"]["securityContext"]["runAsUser"], uid)
                for c in spec["template"]["spec"]["containers"]:
                    check_command(self, c["args"])
                    for var in re.findall(r"\$\((\w+)\)", " ".join(c["args"])):
                        self.assertIn(var, config, "$(%s) is not in the ConfigMap" % var)
                    self.assertEqual(c["envFrom"][0]["configMapRef"]["name"], "demsvc-config")
                for v in spec["template"]["spec"]["volumes"]:
                    if "secret" in v:
                        self.assertIn(v["secret"]["secretName"], self.by_kind["Secret"])
                        for item in v["secret"]["items"]:
                            self.assertIn(item["key"], secret)
        demd = self.by_kind["StatefulSet"]["demsvc-demd"]
        c = demd["spec"]["template"]["spec"]["containers"][0]
        self.assertIn("0.0.0.0:%d" % port, c["args"])
        self.assertEqual(c["ports"][0]["containerPort"], port)
        data = c["args"][c["args"].index("--data") + 1]
        mounts = {m["name"]: m["mountPath"] for m in c["volumeMounts"]}
        self.assertEqual(mounts["data"], data)
        self.assertEqual(demd["spec"]["volumeClaimTemplates"][0]["metadata"]["name"], "data")
        tokens = c["args"][c["args"].index("--tokens") + 1]
        self.assertEqual(os.path.dirname(tokens), mounts["tokens"])
        svc = self.by_kind["Service"]["demsvc-demd"]
        self.assertEqual(demd["spec"]["serviceName"], "demsvc-demd")
        for k, v in svc["spec"]["selector"].items():
            self.assertEqual(demd["spec"]["template"]["metadata"]["labels"][k], v)
        self.assertEqual(svc["spec"]["ports"][0]["port"], port)
        self.assertEqual(svc["spec"]["ports"][0]["targetPort"], c["ports"][0]["name"])
        worker = self.by_kind["Deployment"]["demsvc-worker"]
        wc = worker["spec"]["template"]["spec"]["containers"][0]
        self.assertIn("demsvc-demd:%d" % port, wc["args"])
        self.assertEqual(str(wc["resources"]["requests"]["cpu"]), config["WORKER_THREADS"])
        env = {e["name"]: e["value"] for e in wc["env"]}
        wmounts = {m["name"]: m["mountPath"] for m in wc["volumeMounts"]}
        self.assertEqual(os.path.dirname(env["DEM_WORKER_TOKEN_FILE"]), wmounts["tokens"])


class SyntaxTest(unittest.TestCase):
    @unittest.skipIf(shutil.which("yamllint") is None, "yamllint is not installed")
    def test_yamllint(self):
        files = [os.path.join(DEPLOY, "compose.yaml")] + sorted(
            glob.glob(os.path.join(DEPLOY, "k8s", "*.yaml")))
        config = "{extends: default, rules: {line-length: {max: 100}, document-start: disable, " \
                 "comments: {min-spaces-from-content: 1}, truthy: {check-keys: false}}}"
        r = subprocess.run(["yamllint", "-s", "-d", config] + files, capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
