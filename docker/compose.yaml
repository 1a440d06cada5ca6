# The fiiRay farm: Redis, the API (scheduler, merger, viewer) and N workers.
#   FIIRAY_API_TOKEN=... docker compose -f docker/compose.yaml up -d --build --scale worker=4
# Only the API is published, on 127.0.0.1:8000 unless FIIRAY_BIND_ADDRESS says otherwise
# (0.0.0.0: every address, for workers and viewers on other machines); Redis stays on the
# compose network, without a password. FIIRAY_WORKER_THREADS: render threads a worker (0: all).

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
      - "${FIIRAY_BIND_ADDRESS:-127.0.0.1}:8000:8000"
    volumes:
      - data:/data
    depends_on:
      redis:
        condition: service_healthy
    # Healthy once the API answers a listing with the farm's key (the image has no curl).
    healthcheck:
      test:
        - CMD
        - python
        - -c
        - "import os, urllib.request as r; r.urlopen(r.Request('http://127.0.0.1:8000/api/v1/jobs',
          headers={'Authorization': 'Bearer ' + os.environ['FIIRAY_API_TOKEN']}), timeout=5)"
      interval: 10s
      timeout: 6s
      start_period: 20s
      retries: 5
    # tini as PID 1 forwards SIGTERM and reaps children, so `docker compose stop` is graceful.
    init: true
    # On SIGTERM the farm loop finishes its pass (up to 30 s) and writes a last checkpoint.
    stop_grace_period: 40s
    restart: unless-stopped

  worker:
    build: *fiiray-build
    image: fiiray:local
    pull_policy: build
    command:
      - worker
      - --api
      - http://api:8000
      - --redis
      - redis://redis:6379/0
      - --threads
      - "${FIIRAY_WORKER_THREADS:-0}"
    environment:
      FIIRAY_API_TOKEN: ${FIIRAY_API_TOKEN:?set FIIRAY_API_TOKEN}
    # No container_name and no published ports, so `--scale worker=N` can run N of them.
    depends_on:
      redis:
        condition: service_healthy
      api:
        condition: service_healthy
    init: true
    # SIGTERM gives the chunk being rendered the worker's --shutdown-grace (10 s) and then up
    # to 2 s to hand it back; compose must wait longer than that before it kills.
    stop_grace_period: 20s
    restart: unless-stopped

volumes:
  redis:
  data:
