"""The fiiRay farm worker: claims chunks from Redis, renders them, reports the buffers."""
