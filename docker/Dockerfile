# fleetplan service image: a static-enough release build on Debian, run as an unprivileged user
# with its SQLite database on a volume. Build from the repository root:
#   docker build -f docker/Dockerfile -t fleetplan .
#   docker run -p 8080:8080 -v fleetplan-data:/data fleetplan
# The Swagger UI assets and SQLite are compiled into the binary: nothing is fetched at run time.

FROM rust:1.95-bookworm AS build
WORKDIR /src
# The dependencies first, from the manifests alone, with empty stand-ins for our own targets: this
# layer stays cached across source changes and only a change of Cargo.toml or Cargo.lock rebuilds it.
COPY Cargo.toml Cargo.lock ./
RUN mkdir -p src benches \
    && echo 'fn main() {}' > src/main.rs \
    && touch src/lib.rs \
    && for bench in coordination visibility central fleet; do echo 'fn main() {}' > "benches/$bench.rs"; done \
    && cargo build --release --locked --bin fleetplan \
    && rm -rf src benches
COPY src ./src
COPY assets ./assets
COPY benches ./benches
COPY examples ./examples
# Newer than the stand-ins' build, so cargo rebuilds our crate (and only it).
RUN touch src/lib.rs src/main.rs && cargo build --release --locked --bin fleetplan

FROM debian:bookworm-slim
RUN apt-get update \
    && apt-get install -y --no-install-recommends ca-certificates curl \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --uid 10001 --home-dir /data fleetplan \
    && mkdir -p /data && chown fleetplan /data
COPY --from=build /src/target/release/fleetplan /usr/local/bin/fleetplan
USER fleetplan
VOLUME /data
ENV FLEETPLAN_ADDR=0.0.0.0:8080 \
    FLEETPLAN_DB=/data/fleetplan.db \
    LOG_FORMAT=json
EXPOSE 8080
# Readiness turns 503 at SIGTERM and stays so for FLEETPLAN_SHUTDOWN_DRAIN_MS before the
# listener closes; give `docker stop` a longer timeout than the drain plus the longest deadline.
STOPSIGNAL SIGTERM
HEALTHCHECK --interval=10s --timeout=2s --retries=3 CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
ENTRYPOINT ["fleetplan"]
CMD ["serve"]
