# demsvc on one host: one demd with its database in a named volume, workers that scale.
#
#   bash deploy/make-secrets.sh              # deploy/secrets/tokens and worker_token
#   docker compose -f deploy/compose.yaml up -d --scale worker=3     (or podman-compose)
#   DEMCTL_SERVER=127.0.0.1:50051 DEMCTL_TOKEN=$(sed -n 's/^client://p' deploy/secrets/tokens) \
#     demctl sweep --slopes 30,45,65 --stones 0,30,50,70 --preset quick
#
# Settings: DEMSVC_IMAGE (default localhost/demsvc:latest), DEMD_PORT (50051 on the host),
# WORKER_THREADS (OpenMP threads per worker, default 2; also the worker's CPU limit).
name: demsvc

services:
  demd:
    image: ${DEMSVC_IMAGE:-localhost/demsvc:latest}
    command: ["demd", "--listen", "0.0.0.0:50051", "--data", "/var/lib/demd",
              "--tokens", "/run/secrets/demd_tokens"]
    ports:
      - "${DEMD_PORT:-50051}:50051"
    volumes:
      - demd-data:/var/lib/demd
    secrets:
      - demd_tokens
    healthcheck:
      test: ["CMD", "demctl", "health"]
      interval: 10s
      timeout: 5s
      retries: 3
      start_period: 5s
    restart: unless-stopped
    stop_grace_period: 30s   # demd hands running cases back on SIGTERM

  worker:
    image: ${DEMSVC_IMAGE:-localhost/demsvc:latest}
    command: ["dem-worker", "serve", "--server", "demd:50051",
              "--threads", "${WORKER_THREADS:-2}", "--work", "/tmp/dem-work"]
    environment:
      DEM_WORKER_TOKEN_FILE: /run/secrets/worker_token
    secrets:
      - worker_token
    depends_on:
      demd:
        condition: service_healthy
    restart: unless-stopped
    stop_grace_period: 30s   # the worker hands its case back on SIGTERM
    deploy:
      resources:
        limits:
          cpus: "${WORKER_THREADS:-2}"

volumes:
  demd-data: {}

secrets:
  demd_tokens:
    file: ./secrets/tokens         # role:token lines (client, worker, admin)
  worker_token:
    file: ./secrets/worker_token   # the worker's token alone
