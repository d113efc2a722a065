"""Exports for mapping tools: per-photo records to orthority, ODM and Metashape/Pix4D files, and orthophotos.

Shared by the use cases: :mod:`shoreviz.drone` (corrected photos) and :mod:`shoreviz.positions`
(projection centres) each turn their results into plain :class:`~shoreviz.export.formats.PhotoRecord`
objects; this package never imports either of them.
"""
