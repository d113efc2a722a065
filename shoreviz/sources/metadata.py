"""Read the position and attitude a DJI drone writes into its JPEG photos.

DJI cameras store flight data as XMP (an RDF/XML packet) in the namespace
``http://www.dji.com/drone-dji/1.0/`` (prefix ``drone-dji``). Values are decimal
strings such as ``"+44.20"`` and appear either as attributes of an ``rdf:Description``
(older models: Phantom 3, Inspire 1) or as its child elements (XT2 and newer); both
forms are read. Tags used here:

=============================== ==========================================================
tag                             meaning (field of :class:`PhotoMetadata`)
=============================== ==========================================================
GpsLatitude                     latitude, degrees (``lat_deg``)
GpsLongtitude / GpsLongitude    longitude, degrees; DJI mostly spells it "Longtitude"
                                (``lon_deg``)
AbsoluteAltitude                altitude, m (``alt_m``): ellipsoidal height on RTK models,
                                barometric on consumer models and can be badly off (even
                                negative)
RelativeAltitude                height above the take-off point, m (``rel_alt_m``)
Gimbal{Yaw,Pitch,Roll}Degree    camera gimbal attitude, degrees (``gimbal_*_deg``);
                                pitch -90 is nadir. Values are passed through unchanged
                                (some frames report roll +-180 with yaw flipped)
Flight{Yaw,Pitch,Roll}Degree    aircraft body attitude, degrees (``flight_*_deg``)
DewarpData, DewarpFlag          factory lens calibration string ``"date;fx,fy,cx,cy,k1,
                                k2,p1,p2,k3"`` (raw, ``dewarp_data``) and whether the
                                image is already undistorted (``dewarp_flag``)
CalibratedFocalLength           focal length, px (``calibrated_focal_length_px``)
CalibratedOpticalCenterX/Y      principal point, px
RtkFlag                         RTK solution status, 50 = fixed (``rtk_flag``)
RtkStd{Lon,Lat,Hgt}             RTK standard deviations, m
=============================== ==========================================================

The packet is normally in its own APP1 segment (header ``http://ns.adobe.com/xap/1.0/\\0``)
but the XT2 embeds it inside the EXIF APP1 segment, so other APPn segments are searched
too. Every drone-dji tag is also kept verbatim in :attr:`PhotoMetadata.tags` (e.g.
Flight{X,Y,Z}Speed, CamReverse, GimbalReverse).

Fallbacks from EXIF (cheap: only the TIFF directories are walked, nothing is decoded):
``make``/``model`` come from XMP ``tiff:Make``/``tiff:Model`` or else EXIF IFD0, and
``lat_deg``/``lon_deg`` come from the EXIF GPS directory when the XMP has no GPS tags
(the case of the Phantom 3, Inspire 1 and XT2 photos). ``alt_m`` is only ever taken from
AbsoluteAltitude. Image size is read from the JPEG SOF marker.

A JPEG without XMP is not an error: the result has only the size (and whatever EXIF
gives) filled in, since the values may come from the command line instead.
"""

from __future__ import annotations

import math
import os
import re
import struct
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from shoreviz.errors import MetadataError, PhotoError

__all__ = [
    "APP1",
    "DJI_NS",
    "MAX_SEGMENT_PAYLOAD",
    "SOI",
    "SOS",
    "XML_NAME",
    "XMP_APP1_HEADER",
    "jpeg_segments",
    "PhotoMetadata",
    "read_xmp_packet",
    "parse_dji_xmp",
    "jpeg_size",
    "read_metadata",
]

DJI_NS = "http://www.dji.com/drone-dji/1.0/"
TIFF_NS = "http://ns.adobe.com/tiff/1.0/"
RDF_NS = "http://www.w3.org/1999/02/22-rdf-syntax-ns#"
XMP_APP1_HEADER = b"http://ns.adobe.com/xap/1.0/\x00"
EXIF_APP1_HEADER = b"Exif\x00\x00"

SOI = b"\xff\xd8"
_EOI = b"\xff\xd9"
APP1 = 0xE1
SOS = 0xDA
# SOF0..SOF15 except DHT (C4), JPG (C8) and DAC (CC).
_SOF_MARKERS = frozenset(range(0xC0, 0xD0)) - {0xC4, 0xC8, 0xCC}
# Markers without a length field: TEM, RST0..RST7, SOI, EOI.
_STANDALONE = frozenset([0x01, *range(0xD0, 0xD8), 0xD8, 0xD9])
MAX_SEGMENT_PAYLOAD = 65533  # 16-bit length field includes its own 2 bytes

XML_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_.\-]*$")


@dataclass(frozen=True)
class PhotoMetadata:
    """What a photo says about the camera; every field is None when absent."""

    path: str
    width_px: int | None = None
    height_px: int | None = None
    make: str | None = None
    model: str | None = None
    lat_deg: float | None = None
    lon_deg: float | None = None
    alt_m: float | None = None
    rel_alt_m: float | None = None
    gimbal_yaw_deg: float | None = None
    gimbal_pitch_deg: float | None = None
    gimbal_roll_deg: float | None = None
    flight_yaw_deg: float | None = None
    flight_pitch_deg: float | None = None
    flight_roll_deg: float | None = None
    dewarp_data: str | None = None
    dewarp_flag: int | None = None
    calibrated_focal_length_px: float | None = None
    calibrated_optical_center_x_px: float | None = None
    calibrated_optical_center_y_px: float | None = None
    rtk_flag: int | None = None
    rtk_std_lon_m: float | None = None
    rtk_std_lat_m: float | None = None
    rtk_std_hgt_m: float | None = None
    #: EXIF DateTimeOriginal (local camera clock, no zone), with SubSecTimeOriginal appended as
    #: a decimal fraction when present: ``"2016:06:23 16:31:59"`` or ``"... 16:31:59.25"``.
    datetime_original: str | None = None
    #: EXIF GPSAltitude (negative below sea level by GPSAltitudeRef), m; not used for ``alt_m``.
    exif_gps_alt_m: float | None = None
    #: The file's size in bytes (recorded in a result as ``photo_bytes``: ``ortho`` checks it is this photo).
    file_size_bytes: int | None = None
    #: Every drone-dji tag as its raw string (local name -> value), read-only.
    tags: Mapping[str, str] = field(
        default_factory=lambda: MappingProxyType({}), hash=False, compare=False
    )


# --------------------------------------------------------------------------- JPEG


def jpeg_segments(data: bytes, name: str) -> Iterator[tuple[int, int, int]]:
    """Yield ``(marker, payload_start, payload_end)`` for each header segment.

    Stops after yielding the SOS segment (the entropy-coded data follows it) or at EOI.
    Raises PhotoError if the data is not a JPEG or a segment runs past the end.
    """
    if not data.startswith(SOI):
        raise PhotoError(f"{name}: not a JPEG file (no SOI marker)")
    pos, n = 2, len(data)
    while True:
        if pos >= n:
            raise PhotoError(f"{name}: truncated JPEG (ends inside the header segments)")
        if data[pos] != 0xFF:  # extraneous bytes before a marker: skip them like libjpeg
            pos = data.find(b"\xff", pos)
            if pos < 0:
                raise PhotoError(f"{name}: truncated JPEG (ends inside the header segments)")
        while pos < n and data[pos] == 0xFF:  # 0xFF fill bytes may precede a marker
            pos += 1
        if pos >= n:
            raise PhotoError(f"{name}: truncated JPEG (ends inside a marker)")
        marker = data[pos]
        pos += 1
        if marker in _STANDALONE:
            if marker == 0xD9:
                return
            continue
        if pos + 2 > n:
            raise PhotoError(f"{name}: truncated JPEG (segment 0xFF{marker:02X} has no length)")
        length = (data[pos] << 8) | data[pos + 1]
        if length < 2 or pos + length > n:
            raise PhotoError(f"{name}: truncated JPEG (segment 0xFF{marker:02X} runs past the end)")
        yield marker, pos + 2, pos + length
        pos += length
        if marker == SOS:
            return


def _size_from_sof(data: bytes, start: int, end: int, name: str) -> tuple[int, int]:
    if end - start < 5:
        raise PhotoError(f"{name}: corrupt JPEG (SOF segment too short)")
    height, width = struct.unpack_from(">HH", data, start + 1)
    if width == 0 or height == 0:
        raise PhotoError(f"{name}: unsupported JPEG (SOF gives a zero image size)")
    return width, height


def _jpeg_size(data: bytes, name: str) -> tuple[int, int]:
    for marker, start, end in jpeg_segments(data, name):
        if marker in _SOF_MARKERS:
            return _size_from_sof(data, start, end, name)
    raise PhotoError(f"{name}: corrupt JPEG (no SOF frame header)")


def jpeg_size(data: bytes) -> tuple[int, int]:
    """Return ``(width, height)`` in pixels from the first SOF marker, without decoding.

    Raises PhotoError if ``data`` is not a JPEG or has no SOF marker.
    """
    return _jpeg_size(data, "<JPEG data>")


# --------------------------------------------------------------------------- XMP


def _extract_xmpmeta(raw: bytes) -> str | None:
    """Cut the ``<x:xmpmeta>...</x:xmpmeta>`` element (or a bare rdf:RDF) out of bytes."""
    for open_tag, close_tag in ((b"<x:xmpmeta", b"</x:xmpmeta>"), (b"<rdf:RDF", b"</rdf:RDF>")):
        i = raw.find(open_tag)
        if i < 0:
            continue
        j = raw.find(close_tag, i)
        end = j + len(close_tag) if j >= 0 else len(raw)  # unterminated: let the parser complain
        return raw[i:end].decode("utf-8", errors="replace")
    return None


def _xmp_from_segments(data: bytes, segments: list[tuple[int, int, int]]) -> str | None:
    """XMP text from parsed header segments: a proper XMP APP1 segment first, else a
    packet embedded in any other APPn segment (the DJI XT2 puts it inside the EXIF
    APP1 segment)."""
    for marker, start, end in segments:
        if marker == APP1 and data.startswith(XMP_APP1_HEADER, start):
            text = _extract_xmpmeta(data[start + len(XMP_APP1_HEADER) : end])
            if text is not None:
                return text
    for marker, start, end in segments:
        if 0xE0 <= marker <= 0xEF:
            text = _extract_xmpmeta(data[start:end])
            if text is not None:
                return text
    return None


def read_xmp_packet(data: bytes) -> str | None:
    """Return the XMP packet text (``<x:xmpmeta ...>...</x:xmpmeta>``) of a JPEG, or None.

    APP1 segments are scanned for the XMP header, so the packet may sit behind an EXIF
    segment; failing that, ``<x:xmpmeta`` is searched for inside the other APPn
    segments. If the segment structure is damaged, falls back to a plain byte search
    before the first SOS marker.
    """
    try:
        return _xmp_from_segments(data, list(jpeg_segments(data, "<JPEG data>")))
    except PhotoError:
        if not data.startswith(SOI):
            return None
        sos = data.find(b"\xff\xda")
        return _extract_xmpmeta(data[: sos if sos >= 0 else len(data)])


def _split_tag(tag: str) -> tuple[str, str]:
    """Split ElementTree's ``{namespace}local`` into ``(namespace, local)``."""
    if tag.startswith("{"):
        ns, _, local = tag[1:].partition("}")
        return ns, local
    return "", tag


def _element_value(elem: ET.Element) -> str:
    """Text of a property element; for an rdf:Seq/Alt/Bag, the first rdf:li."""
    text = (elem.text or "").strip()
    if text or len(elem) == 0:
        return text
    for li in elem.iter(f"{{{RDF_NS}}}li"):
        return (li.text or "").strip()
    return "".join(elem.itertext()).strip()


def parse_dji_xmp(xmp: str, *, source: str = "<XMP>") -> dict[str, str]:
    """Map every drone-dji local name in an XMP packet to its raw string value.

    Values are read from attributes (``drone-dji:GimbalYawDegree="+44.20"``) and from
    child elements (``<drone-dji:GimbalYawDegree>44.2</...>``), in every
    rdf:Description; the first occurrence of a name wins. ``tiff:Make`` and
    ``tiff:Model`` are returned too, under those keys. ``source`` names the file in
    error messages. Raises MetadataError if the XML is malformed.
    """
    text = xmp.replace("\x00", "")
    cut = _extract_xmpmeta(text.encode("utf-8"))
    if cut is not None:
        text = cut  # drops an <?xpacket?> wrapper and trailing padding
    try:
        root = ET.fromstring(text.strip())
    except ET.ParseError as exc:
        raise MetadataError(f"{source}: malformed XMP ({exc})") from None

    out: dict[str, str] = {}

    def put(ns: str, local: str, value: str) -> None:
        if ns == DJI_NS:
            out.setdefault(local, value.strip())
        elif ns == TIFF_NS and local in ("Make", "Model"):
            out.setdefault(f"tiff:{local}", value.strip())

    for elem in root.iter():
        for key, value in elem.attrib.items():
            put(*_split_tag(key), value)
        if isinstance(elem.tag, str):
            ns, local = _split_tag(elem.tag)
            if ns in (DJI_NS, TIFF_NS):
                put(ns, local, _element_value(elem))
    return out


# --------------------------------------------------------------------------- EXIF


def _exif_info(data: bytes, start: int, end: int) -> dict[str, object]:
    """Make, Model and GPS latitude/longitude from an EXIF APP1 payload (best effort).

    Any inconsistency simply ends the walk: this is only a fallback for XMP values.
    """
    tiff = data[start + len(EXIF_APP1_HEADER) : end]
    info: dict[str, object] = {}
    if tiff[:4] == b"II*\x00":
        bo = "<"
    elif tiff[:4] == b"MM\x00*":
        bo = ">"
    else:
        return info

    def entries(offset: int) -> dict[int, tuple[int, int, bytes]]:
        """IFD entries: tag -> (type, count, value bytes)."""
        sizes = {1: 1, 2: 1, 3: 2, 4: 4, 5: 8, 7: 1, 9: 4, 10: 8}
        (count,) = struct.unpack_from(bo + "H", tiff, offset)
        result = {}
        for k in range(count):
            tag, typ, n, raw = struct.unpack_from(bo + "HHI4s", tiff, offset + 2 + 12 * k)
            size = sizes.get(typ, 0) * n
            if size <= 4:
                value = raw[:size]
            else:
                (ptr,) = struct.unpack(bo + "I", raw)
                value = tiff[ptr : ptr + size]
                if len(value) != size:
                    continue
            result[tag] = (typ, n, value)
        return result

    def ascii_(entry: tuple[int, int, bytes]) -> str | None:
        typ, _, value = entry
        if typ != 2:
            return None
        return value.split(b"\x00", 1)[0].decode("ascii", errors="replace").strip() or None

    def dms(entry: tuple[int, int, bytes]) -> float | None:
        typ, n, value = entry
        if typ not in (5, 10) or n != 3:  # RATIONAL or SRATIONAL
            return None
        nums = struct.unpack(bo + ("6I" if typ == 5 else "6i"), value)
        if 0 in nums[1::2]:
            return None
        d, m, s = (nums[i] / nums[i + 1] for i in (0, 2, 4))
        return d + m / 60.0 + s / 3600.0

    try:
        (ifd0,) = struct.unpack_from(bo + "I", tiff, 4)
        ifd = entries(ifd0)
        for tag, key in ((0x010F, "make"), (0x0110, "model")):
            if tag in ifd and (value := ascii_(ifd[tag])):
                info[key] = value
        if 0x8825 in ifd and ifd[0x8825][0] == 4:
            (gps_offset,) = struct.unpack(bo + "I", ifd[0x8825][2])
            gps = entries(gps_offset)
            for ref_tag, val_tag, key, negative in ((1, 2, "lat", "S"), (3, 4, "lon", "W")):
                if ref_tag in gps and val_tag in gps:
                    ref, deg = ascii_(gps[ref_tag]), dms(gps[val_tag])
                    if ref in ("N", "S", "E", "W") and deg is not None:
                        info[key] = -deg if ref == negative else deg
            if 6 in gps and gps[6][0] == 5 and gps[6][1] == 1:
                num, den = struct.unpack(bo + "2I", gps[6][2])
                if den:
                    below = 5 in gps and gps[5][2][:1] == b"\x01"
                    info["gps_alt"] = -num / den if below else num / den
        if 0x8769 in ifd and ifd[0x8769][0] == 4:
            (exif_offset,) = struct.unpack(bo + "I", ifd[0x8769][2])
            sub = entries(exif_offset)
            if 0x9003 in sub and (stamp := ascii_(sub[0x9003])):
                frac = ascii_(sub[0x9291]) if 0x9291 in sub else None
                info["datetime_original"] = f"{stamp}.{frac}" if frac and frac.isdigit() else stamp
    except struct.error:
        pass
    return info


# --------------------------------------------------------------------------- metadata

# PhotoMetadata field -> drone-dji tags to try, in order.
_FLOAT_FIELDS: dict[str, tuple[str, ...]] = {
    "lat_deg": ("GpsLatitude",),
    "lon_deg": ("GpsLongtitude", "GpsLongitude"),
    "alt_m": ("AbsoluteAltitude",),
    "rel_alt_m": ("RelativeAltitude",),
    "gimbal_yaw_deg": ("GimbalYawDegree",),
    "gimbal_pitch_deg": ("GimbalPitchDegree",),
    "gimbal_roll_deg": ("GimbalRollDegree",),
    "flight_yaw_deg": ("FlightYawDegree",),
    "flight_pitch_deg": ("FlightPitchDegree",),
    "flight_roll_deg": ("FlightRollDegree",),
    "calibrated_focal_length_px": ("CalibratedFocalLength",),
    "calibrated_optical_center_x_px": ("CalibratedOpticalCenterX",),
    "calibrated_optical_center_y_px": ("CalibratedOpticalCenterY",),
    "rtk_std_lon_m": ("RtkStdLon",),
    "rtk_std_lat_m": ("RtkStdLat",),
    "rtk_std_hgt_m": ("RtkStdHgt",),
}
_INT_FIELDS: dict[str, str] = {"rtk_flag": "RtkFlag", "dewarp_flag": "DewarpFlag"}


def _to_float(value: str, tag: str, name: str) -> float:
    try:
        number = float(value.strip())
    except ValueError:
        number = math.nan
    if not math.isfinite(number):
        raise MetadataError(f"{name}: drone-dji:{tag} is not a number: {value!r}")
    return number


def _to_int(value: str, tag: str, name: str) -> int:
    number = _to_float(value, tag, name)
    if not number.is_integer():
        raise MetadataError(f"{name}: drone-dji:{tag} is not an integer: {value!r}")
    return int(number)


def _fields_from_tags(tags: Mapping[str, str], name: str) -> dict[str, Any]:
    values: dict[str, Any] = {}
    for field_name, candidates in _FLOAT_FIELDS.items():
        for tag in candidates:
            if tags.get(tag):
                values[field_name] = _to_float(tags[tag], tag, name)
                break
    for field_name, tag in _INT_FIELDS.items():
        if tags.get(tag):
            values[field_name] = _to_int(tags[tag], tag, name)
    if tags.get("DewarpData"):
        values["dewarp_data"] = tags["DewarpData"]
    return values


def read_metadata(path: str | os.PathLike) -> PhotoMetadata:
    """Read size, position and attitude of a photo (the file is read once).

    Raises PhotoError if the file cannot be read, is not a JPEG or is truncated, and
    MetadataError if its XMP is malformed or a numeric tag does not parse. A JPEG
    without XMP gives a PhotoMetadata with only the size (and EXIF values) filled in.
    """
    name = os.fspath(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError as exc:
        raise PhotoError(f"{name}: cannot read file ({exc.strerror or exc})") from None
    if not data.startswith(SOI):
        raise PhotoError(f"{name}: not a JPEG file")

    segments = list(jpeg_segments(data, name))
    sof = next(((s, e) for m, s, e in segments if m in _SOF_MARKERS), None)
    if sof is None:
        raise PhotoError(f"{name}: corrupt JPEG (no SOF frame header)")
    size = _size_from_sof(data, *sof, name)
    sos_end = next((e for m, _, e in segments if m == SOS), None)
    if sos_end is None or data.find(_EOI, sos_end) < 0:
        raise PhotoError(f"{name}: truncated JPEG (no end-of-image marker)")
    exif: dict[str, Any] = next(
        (
            _exif_info(data, s, e)
            for m, s, e in segments
            if m == APP1 and data.startswith(EXIF_APP1_HEADER, s)
        ),
        {},
    )
    xmp = _xmp_from_segments(data, segments)

    tags = parse_dji_xmp(xmp, source=name) if xmp is not None else {}
    values = _fields_from_tags(tags, name)
    if "lat_deg" not in values and "lon_deg" not in values and "lat" in exif and "lon" in exif:
        values["lat_deg"], values["lon_deg"] = exif["lat"], exif["lon"]
    lat, lon = values.get("lat_deg"), values.get("lon_deg")
    if lat is not None and not -90.0 <= lat <= 90.0:
        raise MetadataError(f"{name}: latitude out of range: {lat}")
    if lon is not None and not -180.0 <= lon <= 180.0:
        raise MetadataError(f"{name}: longitude out of range: {lon}")

    if "datetime_original" in exif:
        values["datetime_original"] = exif["datetime_original"]
    if "gps_alt" in exif:
        values["exif_gps_alt_m"] = exif["gps_alt"]
    dji_tags = {k: v for k, v in tags.items() if not k.startswith("tiff:")}
    return PhotoMetadata(
        path=name,
        width_px=size[0],
        height_px=size[1],
        make=tags.get("tiff:Make") or exif.get("make"),
        model=tags.get("tiff:Model") or exif.get("model"),
        tags=MappingProxyType(dji_tags),
        file_size_bytes=len(data),
        **values,
    )
