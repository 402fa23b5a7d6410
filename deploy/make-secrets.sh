#!/usr/bin/env bash
# Creates deploy/secrets/tokens (client, worker and admin tokens, demd's --tokens format) and
# deploy/secrets/worker_token (the worker's alone) for compose, unless they exist; prints the
# client token. Kubernetes: kubectl create secret generic demsvc-tokens
#   --from-file=tokens=deploy/secrets/tokens --from-file=worker_token=deploy/secrets/worker_token
set -euo pipefail
cd "$(dirname "$0")"
mkdir -p secrets
chmod 700 secrets
# The files are mounted into containers that run as uid 10001: readable (0644) inside a
# folder only the owner may enter (0700).
if [ ! -f secrets/tokens ]; then
  {
    echo "# role:token, one a line (demd --tokens)"
    echo "client:$(head -c 16 /dev/urandom | od -An -tx1 | tr -d ' \n')"
    echo "worker:$(head -c 16 /dev/urandom | od -An -tx1 | tr -d ' \n')"
    echo "admin:$(head -c 16 /dev/urandom | od -An -tx1 | tr -d ' \n')"
  } > secrets/tokens
fi
sed -n 's/^worker://p' secrets/tokens > secrets/worker_token
chmod 644 secrets/tokens secrets/worker_token
echo "client token: $(sed -n 's/^client://p' secrets/tokens)"
