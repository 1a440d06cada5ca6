"""The fiiRay farm service: HTTP API, scheduler, merger."""
