"""The matcher, generic over a CameraModel and a PoseModel: edges, the distance-field score,
the coarse-to-fine search, the refinement, observability and the trust decision (the one verdict)."""
