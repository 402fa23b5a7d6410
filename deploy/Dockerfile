# demsvc image: demd, dem-worker and demctl in one image, run as a non-root user.
#
#   podman build --format docker --network host --build-arg BASE=localhost/bookworm-base \
#     -f deploy/Dockerfile -t localhost/demsvc .          (context: the repository root)
#
# Stage 1 builds with the unit tests of the store and the service's validation and runs them;
# stage 2 holds only the runtime libraries. demd is the container's first process and handles
# SIGTERM (it hands running cases back and flushes the database). The default command serves
# on 0.0.0.0:50051 with the database in the volume /var/lib/demd; run a worker with
#   dem-worker serve --server HOST:50051 --threads N
ARG BASE=debian:bookworm-slim

FROM ${BASE} AS build
ARG JOBS=2
ARG VERSION=""
WORKDIR /src
# The dependencies first: this layer stays cached while the sources change.
COPY deploy/install-deps.sh deploy/install-deps.sh
RUN bash deploy/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
RUN cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DDEMSVC_VERSION_OVERRIDE="${VERSION}" \
 && cmake --build /build -j "${JOBS}" --target demd dem-worker demctl server_tests \
 && /build/tests/server_tests --gtest_brief=1 \
 && /build/worker/dem-worker presets > /dev/null

FROM ${BASE}
ENV DEBIAN_FRONTEND=noninteractive
RUN apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends libgrpc++1.51 libgrpc29 libprotobuf32 \
      libsqlite3-0 libspdlog1.10 libfmt9 libgomp1 libssl3 libgdal32 ca-certificates \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --user-group --home-dir /var/lib/demd --create-home dem
COPY --from=build /build/server/demd /build/worker/dem-worker /build/client/demctl /usr/local/bin/
USER dem
WORKDIR /var/lib/demd
VOLUME /var/lib/demd
EXPOSE 50051
# demctl inside the container (the health check) talks to this demd.
ENV DEMCTL_SERVER=127.0.0.1:50051
HEALTHCHECK --interval=10s --timeout=5s --start-period=5s --retries=3 CMD ["demctl", "health"]
CMD ["demd", "--listen", "0.0.0.0:50051", "--data", "/var/lib/demd"]
