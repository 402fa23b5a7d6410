# Settings of demd and the workers (flags of the same names; see docs/service.md).
apiVersion: v1
kind: ConfigMap
metadata:
  name: demsvc-config
  labels:
    app.kubernetes.io/name: demsvc
data:
  LEASE_SECONDS: "30"      # demd --lease-seconds
  MAX_ATTEMPTS: "3"        # demd --max-attempts
  LOG_LEVEL: "info"        # demd --log-level
  WORKER_THREADS: "2"      # dem-worker serve --threads; keep equal to the worker's CPU request
