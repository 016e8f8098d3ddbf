# One fleetplan replica with its database on a named volume. API keys come from the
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
volumes:
  fleetplan-data:
