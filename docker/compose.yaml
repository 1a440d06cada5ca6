# The fiiRay farm: Redis, the API (scheduler, merger, viewer) and N workers.
#   FIIRAY_API_TOKEN=... docker compose -f docker/compose.yaml up -d --build --scale worker=4
# Only the API is published (port 8000); Redis stays on the compose network, without a password.

name: fiiray

x-fiiray-build: &fiiray-build
  context: ..
  dockerfile: docker/Dockerfile

services:
  redis:
    image: redis:7
    command: ["redis-server", "--appendonly", "yes", "--appendfsync", "everysec"]
    volumes:
      - redis:/data
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 20
    restart: unless-stopped

  api:
    build: *fiiray-build
    image: fiiray:local
    # Always build (a cached no-op when nothing changed) rather than look for fiiray:local on
    # Docker Hub, which compose otherwise tries first for a service with both build and image.
    pull_policy: build
    command: ["serve", "--host", "0.0.0.0", "--port", "8000", "--data", "/data", "--workers", "0"]
    environment:
      FIIRAY_REDIS_URL: redis://redis:6379/0
      FIIRAY_API_TOKEN: ${FIIRAY_API_TOKEN:?set FIIRAY_API_TOKEN}
    ports:
      - "8000:8000"
    volumes:
      - data:/data
    depends_on:
      redis:
        condition: service_healthy
    # tini as PID 1 forwards SIGTERM and reaps children, so `docker compose stop` is graceful.
    init: true
    restart: unless-stopped

  worker:
    build: *fiiray-build
    image: fiiray:local
    pull_policy: build
    command: ["worker", "--api", "http://api:8000", "--redis", "redis://redis:6379/0"]
    environment:
      FIIRAY_API_TOKEN: ${FIIRAY_API_TOKEN:?set FIIRAY_API_TOKEN}
    # No container_name and no published ports, so `--scale worker=N` can run N of them.
    depends_on:
      redis:
        condition: service_healthy
      api:
        condition: service_started
    init: true
    # The API may still be starting when a worker first connects; restarting covers that.
    restart: unless-stopped

volumes:
  redis:
  data:
