"""fiiRay: a physically based path tracer."""
