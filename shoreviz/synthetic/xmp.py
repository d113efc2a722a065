"""DJI XMP *writing*, for synthetic photos only (the library reads XMP, never writes it)."""

from __future__ import annotations

import struct
from collections.abc import Mapping
from xml.sax.saxutils import escape, quoteattr

from ..errors import MetadataError
from ..sources.metadata import (
    APP1,
    DJI_NS,
    MAX_SEGMENT_PAYLOAD,
    RDF_NS,
    SOI,
    SOS,
    TIFF_NS,
    XML_NAME,
    XMP_APP1_HEADER,
    jpeg_segments,
)


def insert_xmp(
    jpeg: bytes,
    tags: Mapping[str, str],
    make: str | None = None,
    model: str | None = None,
) -> bytes:
    """Return a copy of ``jpeg`` carrying DJI-style XMP (for the simulator).

    A new APP1 XMP segment is placed right after SOI with one rdf:Description holding
    ``drone-dji:<name>="<value>"`` attributes (values written as given, e.g. "+44.20")
    and ``tiff:Make``/``tiff:Model`` if given. Existing XMP APP1 segments are dropped so
    the result carries a single packet. The input is not modified.
    """
    name = "<JPEG data>"
    kept = bytearray(SOI)
    pos = 2
    for marker, start, end in jpeg_segments(jpeg, name):
        seg_start = start - 4  # marker (2 bytes) + length (2 bytes)
        if marker == SOS:
            kept += jpeg[pos:]  # SOS header and entropy-coded data as they are
            pos = len(jpeg)
            break
        if not (marker == APP1 and jpeg.startswith(XMP_APP1_HEADER, start)):
            kept += jpeg[pos:end]  # includes any fill bytes before the marker
        else:
            kept += jpeg[pos:seg_start]
        pos = end
    kept += jpeg[pos:]

    attrs = []
    if make is not None:
        attrs.append(f"tiff:Make={quoteattr(make)}")
    if model is not None:
        attrs.append(f"tiff:Model={quoteattr(model)}")
    for key, value in tags.items():
        if not XML_NAME.match(key):
            raise MetadataError(f"{name}: invalid drone-dji tag name {key!r}")
        attrs.append(f"drone-dji:{key}={quoteattr(str(value))}")
    packet = (
        '<?xpacket begin="\ufeff" id="W5M0MpCehiHzreSzNTczkc9d"?>\n'
        '<x:xmpmeta xmlns:x="adobe:ns:meta/">\n'
        f' <rdf:RDF xmlns:rdf="{escape(RDF_NS)}">\n'
        '  <rdf:Description rdf:about="DJI Meta Data"\n'
        f'    xmlns:tiff="{TIFF_NS}"\n'
        f'    xmlns:drone-dji="{DJI_NS}"'
        + "".join(f"\n   {a}" for a in attrs)
        + "/>\n </rdf:RDF>\n</x:xmpmeta>\n"
        '<?xpacket end="w"?>'
    ).encode("utf-8")
    payload = XMP_APP1_HEADER + packet
    if len(payload) > MAX_SEGMENT_PAYLOAD:
        raise MetadataError(
            f"{name}: XMP packet too large for one APP1 segment ({len(payload)} bytes)"
        )
    segment = b"\xff\xe1" + struct.pack(">H", len(payload) + 2) + payload
    return bytes(kept[:2]) + segment + bytes(kept[2:])
