# syntax=docker/dockerfile:1
# rlc: build and test with the very scripts CI runs, then a slim runtime image.
FROM debian:12 AS build
WORKDIR /src
COPY scripts/install-deps.sh scripts/install-deps.sh
# Only what building and testing rlc needs: no Chromium, Node, PostgreSQL server or clang.
RUN scripts/install-deps.sh build check
COPY . .
# No .git in the context (.dockerignore): pass the commit to record it in every result, e.g.
#   docker build --build-arg RLC_SOURCE_COMMIT=$(git rev-parse HEAD) .
ARG RLC_SOURCE_COMMIT=unknown
RUN scripts/build.sh release && ctest --test-dir build/release --output-on-failure --label-exclude slow

FROM debian:12-slim AS runtime
RUN apt-get update && apt-get install -y --no-install-recommends \
      coinor-libipopt1v5 libopenblas0-serial libcpp-httplib0.11 libsqlite3-0 libpq5 curl ca-certificates \
    && rm -rf /var/lib/apt/lists/*
RUN useradd --system --create-home --home-dir /home/rlc rlc && mkdir -p /data && chown rlc /data
COPY --from=build /src/build/release/server/rlc /usr/local/bin/rlc
COPY --from=build /src/static /usr/share/rlc/static
COPY --from=build /src/examples /usr/share/rlc/examples
USER rlc
ENV RLC_BIND=0.0.0.0 RLC_PORT=8080 RLC_DB=/data/rlc.db RLC_STATIC_DIR=/usr/share/rlc/static
EXPOSE 8080
VOLUME ["/data"]
# Shell form, so that the port is the container's RLC_PORT when the check runs.
HEALTHCHECK --interval=10s --timeout=3s --retries=3 CMD curl -fsS "http://127.0.0.1:${RLC_PORT:-8080}/healthz" || exit 1
# `rlc serve` by default; the compose file's worker service runs `rlc worker` from this image.
ENTRYPOINT ["rlc", "serve"]
