"""Geodesy: the local level frame and angle conventions, shoreline heights, and chart lines in
the camera's local frame."""
