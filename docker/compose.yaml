# One fleetplan replica with its SQLite database on a named volume (not run here: this machine has
# no Docker engine; the files are kept exact by hand). API keys come from the
# environment of `docker compose up` (FLEETPLAN_API_KEYS=alpha:KEY,...), never from this file.
#
# The `replicas` profile instead runs PostgreSQL and two replicas sharing its schedule behind
# HAProxy on port 8090 (see README, "Choosing a store"):
#   POSTGRES_PASSWORD=... docker compose -f docker/compose.yaml --profile replicas up
services:
  fleetplan:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    ports:
      - "8080:8080"
    environment:
      FLEETPLAN_API_KEYS: ${FLEETPLAN_API_KEYS:-}
      FLEETPLAN_SHUTDOWN_DRAIN_MS: "5000"
    volumes:
      - fleetplan-data:/data
    stop_grace_period: 75s
  # A k6 load test against the service (the official image; see loadtests/README.md). It shares
  # the service's network namespace, so the scripts' loopback-only BASE_URL reaches it. Enable by
  # uncommenting, then: docker compose -f docker/compose.yaml run --rm k6
  # k6:
  #   image: grafana/k6:1.1.0
  #   network_mode: "service:fleetplan"
  #   depends_on:
  #     - fleetplan
  #   command: run /scripts/plan.js
  #   environment:
  #     BASE_URL: http://127.0.0.1:8080
  #     API_KEYS: ${FLEETPLAN_API_KEYS:-}
  #     VUS: "8"
  #     DURATION: 30s
  #   volumes:
  #     - ../loadtests:/scripts:ro
  #     - ../examples:/examples:ro
  postgres:
    profiles: [replicas]
    image: postgres:15-bookworm
    environment:
      POSTGRES_USER: fleetplan
      POSTGRES_DB: fleetplan
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD}
    volumes:
      - fleetplan-postgres:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U fleetplan -d fleetplan"]
      interval: 2s
      timeout: 2s
      retries: 30
  replica-a: &replica
    profiles: [replicas]
    build:
      context: ..
      dockerfile: docker/Dockerfile
    environment:
      FLEETPLAN_DB: postgres://fleetplan:${POSTGRES_PASSWORD}@postgres:5432/fleetplan
      FLEETPLAN_API_KEYS: ${FLEETPLAN_API_KEYS:-}
      FLEETPLAN_SHUTDOWN_DRAIN_MS: "5000"
    depends_on:
      postgres:
        condition: service_healthy
    stop_grace_period: 75s
  replica-b: *replica
  proxy:
    profiles: [replicas]
    image: haproxy:2.8
    ports:
      - "8090:8090"
    volumes:
      - ./haproxy.cfg:/usr/local/etc/haproxy/haproxy.cfg:ro
    depends_on:
      - replica-a
      - replica-b
volumes:
  fleetplan-data:
  fleetplan-postgres:
