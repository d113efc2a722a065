"""Readers of what a user gives: charts and vector shorelines (S-57 through GDAL), and photo
metadata (DJI XMP, EXIF)."""
