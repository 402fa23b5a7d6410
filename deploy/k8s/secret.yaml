# Bearer tokens. REPLACE the placeholders before applying (or create the Secret from the
# files of deploy/make-secrets.sh:
#   kubectl create secret generic demsvc-tokens --from-file=tokens=deploy/secrets/tokens \
#     --from-file=worker_token=deploy/secrets/worker_token)
# `tokens` is demd's --tokens file (role:token lines); `worker_token` the workers' token.
apiVersion: v1
kind: Secret
metadata:
  name: demsvc-tokens
  labels:
    app.kubernetes.io/name: demsvc
type: Opaque
stringData:
  tokens: |
    client:replace-me-client-token
    worker:replace-me-worker-token
    admin:replace-me-admin-token
  worker_token: replace-me-worker-token
