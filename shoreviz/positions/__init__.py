"""Projection centres (seed 3): GNSS positions plus the lever arm against an aerial
triangulation's camera centres (``positions``), and the AT readers."""
