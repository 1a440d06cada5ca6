# syntax=docker/dockerfile:1
# fiiRay image: the `fiiray` command (render, serve, worker). Build from the repository root:
#   docker build -f docker/Dockerfile -t fiiray:local .
# or through docker/compose.yaml. The native module is compiled for x86-64-v3 (AVX2) by
# default, so the image runs on any x86-64 CPU from about 2015 on; FIIRAY_NATIVE_ARCH stays OFF
# because -march=native would tie the image to the build machine's CPU.

ARG PYTHON_IMAGE=python:3.11-slim-bookworm

FROM ${PYTHON_IMAGE} AS builder
RUN apt-get update \
 && apt-get install -y --no-install-recommends build-essential cmake \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
ENV FIIRAY_NATIVE_ARCH=OFF \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    PIP_ROOT_USER_ACTION=ignore
# Wheels for fiiray and every dependency (the denoiser, Open Image Denoise, included), so the
# runtime stage installs offline and needs no compiler. The cache mount keeps downloaded wheels
# between builds.
RUN --mount=type=cache,target=/root/.cache/pip \
    pip wheel ".[denoise]" -w /wheels

FROM ${PYTHON_IMAGE} AS runtime
ENV PYTHONUNBUFFERED=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_ROOT_USER_ACTION=ignore
# Bind-mount the wheels instead of COPYing them: they would stay in a layer otherwise.
RUN --mount=type=bind,from=builder,source=/wheels,target=/wheels \
    pip install --no-index --find-links /wheels "fiiray[denoise]"
# /data is created here, owned by fiiray, because a fresh named volume mounted on it copies
# this ownership; no VOLUME line, so worker containers do not each get an anonymous volume.
RUN useradd --system --user-group --uid 10001 --create-home --home-dir /home/fiiray fiiray \
 && mkdir /data \
 && chown fiiray:fiiray /data
USER fiiray
WORKDIR /data
EXPOSE 8000
ENTRYPOINT ["fiiray"]
CMD ["--help"]
