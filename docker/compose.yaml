# One fleetplan replica with its database on a named volume (not run here: this machine has no
# Docker engine; the files are kept exact by hand). API keys come from the
# environment of `docker compose up` (FLEETPLAN_API_KEYS=alpha:KEY,...), never from this file.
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
volumes:
  fleetplan-data:
