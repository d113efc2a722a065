"""The drone's use case (seed 1): a frame camera's yaw, pitch and roll from the chart's shoreline,
for one photo (``correct``), a flight (``batch``) and its evaluation against reference angles."""
