"""Tests for shoreviz.sources.metadata.

Expected values for the shared photos were read independently of the module: the XMP
attributes with ``strings``/``grep`` on the files, the EXIF GPS degrees/minutes/seconds
and image sizes with Pillow.
"""

from __future__ import annotations

import dataclasses
import struct
from pathlib import Path

import cv2
import numpy as np
import pytest
from conftest import need

from shoreviz.errors import MetadataError, PhotoError
from shoreviz.sources.metadata import (
    DJI_NS,
    PhotoMetadata,
    jpeg_size,
    parse_dji_xmp,
    read_metadata,
    read_xmp_packet,
)
from shoreviz.synthetic import insert_xmp

PHOTOS = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "photos"

DEWARP = (
    "2020-01-01;3670.0,3663.45,-2.89,-0.88,-0.262391,0.111511,0.000859802,"
    "-0.000259255,-0.0396721"
)


def _photo(name: str) -> Path:
    return need(PHOTOS / name)  # skips, or fails under CI, when the shared photo is missing


def _tiny_jpeg(width: int = 16, height: int = 8) -> bytes:
    img = np.zeros((height, width, 3), np.uint8)
    img[:, : width // 2] = (0, 128, 255)
    ok, buf = cv2.imencode(".jpg", img)
    assert ok
    return buf.tobytes()


def _app1(payload: bytes) -> bytes:
    return b"\xff\xe1" + struct.pack(">H", len(payload) + 2) + payload


def _with_segments(jpeg: bytes, *segments: bytes) -> bytes:
    """Put raw segments right after SOI."""
    return jpeg[:2] + b"".join(segments) + jpeg[2:]


def _xmp_segment(packet: str) -> bytes:
    return _app1(b"http://ns.adobe.com/xap/1.0/\x00" + packet.encode("utf-8"))


def _write(tmp_path: Path, data: bytes, name: str = "photo.jpg") -> Path:
    path = tmp_path / name
    path.write_bytes(data)
    return path


# ----------------------------------------------------------------- real photos

REAL = {
    "DJI_0030.JPG": dict(
        size=(4000, 2250), make="DJI", model="FC300S",
        lat=46 + 50 / 60 + 32.2138 / 3600, lon=-(91 + 59 / 60 + 38.703 / 3600),
        alt=198.61, rel_alt=40.10, gimbal=(44.20, -89.90, 0.00), flight=(46.20, 1.30, 2.90),
        rtk=None,
        tags={"AbsoluteAltitude", "RelativeAltitude", "GimbalRollDegree", "GimbalYawDegree",
              "GimbalPitchDegree", "FlightRollDegree", "FlightYawDegree", "FlightPitchDegree"},
    ),
    "DJI_0031.JPG": dict(
        size=(4000, 2250), make="DJI", model="FC300S",
        lat=46 + 50 / 60 + 32.5373 / 3600, lon=-(91 + 59 / 60 + 38.2328 / 3600),
        alt=198.71, rel_alt=40.20, gimbal=(41.40, -89.90, 0.00), flight=(38.10, 0.10, 1.90),
        rtk=None,
        tags={"AbsoluteAltitude", "RelativeAltitude", "GimbalRollDegree", "GimbalYawDegree",
              "GimbalPitchDegree", "FlightRollDegree", "FlightYawDegree", "FlightPitchDegree"},
    ),
    "DJI_Zenmuse_X3.JPG": dict(
        size=(4000, 2250), make="DJI", model="FC350",
        lat=50 + 51 / 60 + 32.5779 / 3600, lon=4 + 40 / 60 + 43.3816 / 3600,
        alt=-116.63, rel_alt=29.40, gimbal=(46.60, -90.00, 0.00), flight=(44.70, 0.20, -8.70),
        rtk=None,
        tags={"AbsoluteAltitude", "RelativeAltitude", "GimbalRollDegree", "GimbalYawDegree",
              "GimbalPitchDegree", "FlightRollDegree", "FlightYawDegree", "FlightPitchDegree",
              "FlightXSpeed", "FlightYSpeed", "FlightZSpeed", "CamReverse", "GimbalReverse"},
    ),
    "DJI_Zenmuse_XT2_640_R_13mm.jpg": dict(
        size=(4000, 3000), make="DJI", model="XT2",
        lat=39 + 55 / 60 + 3.4927368 / 3600, lon=-(2 + 49 / 60 + 22.7140048 / 3600),
        alt=881.609192, rel_alt=34.400002, gimbal=(89.300003, -89.900002, 0.0),
        flight=(90.0, -2.4, -6.5), rtk=0,
        tags={"AbsoluteAltitude", "RelativeAltitude", "GimbalRollDegree", "GimbalYawDegree",
              "GimbalPitchDegree", "FlightRollDegree", "FlightYawDegree", "FlightPitchDegree",
              "CamReverse", "GimbalReverse", "RtkFlag"},
    ),
}


@pytest.mark.parametrize("name", sorted(REAL))
def test_real_photo(name: str) -> None:
    exp = REAL[name]
    path = _photo(name)
    md = read_metadata(path)
    assert md.path == str(path)
    assert (md.width_px, md.height_px) == exp["size"]
    assert jpeg_size(path.read_bytes()) == exp["size"]
    assert (md.make, md.model) == (exp["make"], exp["model"])
    assert md.lat_deg == pytest.approx(exp["lat"], abs=1e-9)
    assert md.lon_deg == pytest.approx(exp["lon"], abs=1e-9)
    assert md.alt_m == pytest.approx(exp["alt"])
    assert md.rel_alt_m == pytest.approx(exp["rel_alt"])
    assert (md.gimbal_yaw_deg, md.gimbal_pitch_deg, md.gimbal_roll_deg) == pytest.approx(
        exp["gimbal"]
    )
    assert (md.flight_yaw_deg, md.flight_pitch_deg, md.flight_roll_deg) == pytest.approx(
        exp["flight"]
    )
    assert md.rtk_flag == exp["rtk"]
    assert set(md.tags) == exp["tags"]
    assert md.dewarp_data is None and md.dewarp_flag is None
    assert md.calibrated_focal_length_px is None


def test_x3_negative_absolute_altitude() -> None:
    md = read_metadata(_photo("DJI_Zenmuse_X3.JPG"))
    assert md.alt_m == -116.63
    assert md.tags["AbsoluteAltitude"] == "-116.63"
    assert md.rel_alt_m == 29.40


def test_raw_tag_strings_are_kept() -> None:
    md = read_metadata(_photo("DJI_0030.JPG"))
    assert md.tags["GimbalYawDegree"] == "+44.20"
    assert md.tags["GimbalPitchDegree"] == "-89.90"
    with pytest.raises(TypeError):
        md.tags["GimbalYawDegree"] = "0"  # type: ignore[index]


def test_xt2_xmp_inside_exif_segment_in_element_form() -> None:
    data = _photo("DJI_Zenmuse_XT2_640_R_13mm.jpg").read_bytes()
    packet = read_xmp_packet(data)
    assert packet is not None
    assert packet.startswith("<x:xmpmeta") and packet.endswith("</x:xmpmeta>")
    assert "<drone-dji:RtkFlag>0</drone-dji:RtkFlag>" in packet
    assert parse_dji_xmp(packet)["GimbalYawDegree"] == "89.300003"


def test_real_packet_text() -> None:
    packet = read_xmp_packet(_photo("DJI_0031.JPG").read_bytes())
    assert packet is not None and 'drone-dji:GimbalYawDegree="+41.40"' in packet
    tags = parse_dji_xmp(packet)
    assert tags["tiff:Make"] == "DJI" and tags["tiff:Model"] == "FC300S"


# ----------------------------------------------------------------- XMP parsing

ELEMENT_PACKET = f"""<?xpacket begin="\ufeff" id="W5M0MpCehiHzreSzNTczkc9d"?>
<x:xmpmeta xmlns:x="adobe:ns:meta/">
 <rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#">
  <rdf:Description rdf:about="" xmlns:tiff="http://ns.adobe.com/tiff/1.0/">
   <tiff:Make>DJI</tiff:Make>
   <tiff:Model>M3E</tiff:Model>
  </rdf:Description>
  <rdf:Description rdf:about="" xmlns:dji="{DJI_NS}">
   <dji:GpsLatitude> +47.25612 </dji:GpsLatitude>
   <dji:GpsLongtitude>-122.43901</dji:GpsLongtitude>
   <dji:AbsoluteAltitude>+131.44</dji:AbsoluteAltitude>
   <dji:RelativeAltitude>+100.02</dji:RelativeAltitude>
   <dji:GimbalYawDegree>-12.5</dji:GimbalYawDegree>
   <dji:GimbalPitchDegree>-45.0</dji:GimbalPitchDegree>
   <dji:GimbalRollDegree>+0.1</dji:GimbalRollDegree>
   <dji:RtkFlag>50</dji:RtkFlag>
   <dji:RtkStdLon>0.011</dji:RtkStdLon>
   <dji:RtkStdLat>0.012</dji:RtkStdLat>
   <dji:RtkStdHgt>0.025</dji:RtkStdHgt>
  </rdf:Description>
  <rdf:Description rdf:about="" xmlns:drone-dji="{DJI_NS}"
     drone-dji:FlightYawDegree="-13.0" drone-dji:CalibratedFocalLength="3713.29"/>
 </rdf:RDF>
</x:xmpmeta>
{" " * 2000}
<?xpacket end="w"?>"""


def test_parse_element_form_several_descriptions_and_wrapper() -> None:
    tags = parse_dji_xmp(ELEMENT_PACKET)
    assert tags["GpsLatitude"] == "+47.25612"
    assert tags["GpsLongtitude"] == "-122.43901"
    assert tags["RtkFlag"] == "50"
    assert tags["FlightYawDegree"] == "-13.0"  # attribute form in another Description
    assert tags["tiff:Make"] == "DJI" and tags["tiff:Model"] == "M3E"


def test_read_metadata_element_form(tmp_path: Path) -> None:
    path = _write(tmp_path, _with_segments(_tiny_jpeg(), _xmp_segment(ELEMENT_PACKET)))
    md = read_metadata(path)
    assert (md.width_px, md.height_px) == (16, 8)
    assert (md.make, md.model) == ("DJI", "M3E")
    assert (md.lat_deg, md.lon_deg) == (47.25612, -122.43901)
    assert (md.alt_m, md.rel_alt_m) == (131.44, 100.02)
    assert (md.gimbal_yaw_deg, md.gimbal_pitch_deg, md.gimbal_roll_deg) == (-12.5, -45.0, 0.1)
    assert md.flight_yaw_deg == -13.0 and md.flight_pitch_deg is None
    assert md.calibrated_focal_length_px == 3713.29
    assert md.rtk_flag == 50
    assert (md.rtk_std_lon_m, md.rtk_std_lat_m, md.rtk_std_hgt_m) == (0.011, 0.012, 0.025)
    assert "tiff:Make" not in md.tags


def test_gps_longitude_alternative_spelling(tmp_path: Path) -> None:
    jpeg = insert_xmp(_tiny_jpeg(), {"GpsLatitude": "-33.85", "GpsLongitude": "+151.21"})
    md = read_metadata(_write(tmp_path, jpeg))
    assert (md.lat_deg, md.lon_deg) == (-33.85, 151.21)


def test_dji_spelling_wins_over_alternative() -> None:
    tags = {"GpsLatitude": "1", "GpsLongtitude": "2", "GpsLongitude": "3"}
    packet = read_xmp_packet(insert_xmp(_tiny_jpeg(), tags))
    assert packet is not None
    assert parse_dji_xmp(packet) == tags


def test_xmp_in_later_app1_segment(tmp_path: Path) -> None:
    exif = _app1(b"Exif\x00\x00" + b"MM\x00*\x00\x00\x00\x08\x00\x00" + b"\x00" * 4)
    packet = (
        '<x:xmpmeta xmlns:x="adobe:ns:meta/">'
        '<rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#">'
        f'<rdf:Description xmlns:drone-dji="{DJI_NS}" drone-dji:GimbalYawDegree="+7.5"/>'
        "</rdf:RDF></x:xmpmeta>"
    )
    path = _write(tmp_path, _with_segments(_tiny_jpeg(), exif, _xmp_segment(packet)))
    assert read_metadata(path).gimbal_yaw_deg == 7.5


def test_jpeg_without_xmp_gives_size_only(tmp_path: Path) -> None:
    jpeg = _tiny_jpeg(24, 10)
    assert read_xmp_packet(jpeg) is None
    md = read_metadata(_write(tmp_path, jpeg))
    assert (md.width_px, md.height_px) == (24, 10)
    assert md == PhotoMetadata(path=md.path, width_px=24, height_px=10, file_size_bytes=len(jpeg))  # and the file size
    assert dict(md.tags) == {}


def test_malformed_xml_raises_metadata_error(tmp_path: Path) -> None:
    bad = f'<x:xmpmeta xmlns:x="adobe:ns:meta/"><rdf:RDF xmlns:d="{DJI_NS}"><oops></x:xmpmeta>'
    path = _write(tmp_path, _with_segments(_tiny_jpeg(), _xmp_segment(bad)), "bad_xml.jpg")
    with pytest.raises(MetadataError, match=r"bad_xml\.jpg: malformed XMP") as info:
        read_metadata(path)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    "tag,value",
    [("GimbalYawDegree", "+4x.20"), ("AbsoluteAltitude", "nan"), ("RtkFlag", "fixed")],
)
def test_malformed_number_raises_metadata_error(tmp_path: Path, tag: str, value: str) -> None:
    path = _write(tmp_path, insert_xmp(_tiny_jpeg(), {tag: value}), "bad_number.jpg")
    with pytest.raises(MetadataError) as info:
        read_metadata(path)
    msg = str(info.value)
    assert "bad_number.jpg" in msg and f"drone-dji:{tag}" in msg and repr(value) in msg
    assert "\n" not in msg


def test_int_fields_accept_float_notation(tmp_path: Path) -> None:
    path = _write(tmp_path, insert_xmp(_tiny_jpeg(), {"RtkFlag": "50.0", "DewarpFlag": " 1 "}))
    md = read_metadata(path)
    assert md.rtk_flag == 50 and isinstance(md.rtk_flag, int)
    assert md.dewarp_flag == 1


def test_int_field_rejects_fraction(tmp_path: Path) -> None:
    path = _write(tmp_path, insert_xmp(_tiny_jpeg(), {"RtkFlag": "50.5"}), "frac.jpg")
    with pytest.raises(MetadataError, match=r"frac\.jpg.*RtkFlag.*'50\.5'"):
        read_metadata(path)


def test_latitude_out_of_range(tmp_path: Path) -> None:
    path = _write(tmp_path, insert_xmp(_tiny_jpeg(), {"GpsLatitude": "+95.0"}), "lat.jpg")
    with pytest.raises(MetadataError, match=r"lat\.jpg: latitude out of range"):
        read_metadata(path)


# ----------------------------------------------------------------- insert_xmp

def test_insert_xmp_round_trip(tmp_path: Path) -> None:
    original = _tiny_jpeg(32, 20)
    before = bytes(original)
    tags = {
        "GpsLatitude": "+38.97650",
        "GpsLongtitude": "-76.48350",
        "AbsoluteAltitude": "+131.44",
        "RelativeAltitude": "+100.00",
        "GimbalYawDegree": "+44.20",
        "GimbalPitchDegree": "-90.00",
        "GimbalRollDegree": "+0.00",
        "FlightYawDegree": "+45.10",
        "FlightPitchDegree": "-1.20",
        "FlightRollDegree": "+0.80",
        "DewarpData": DEWARP,
        "DewarpFlag": "0",
        "CalibratedFocalLength": "3666.67",
        "CalibratedOpticalCenterX": "2736.0",
        "CalibratedOpticalCenterY": "1824.0",
        "RtkFlag": "50",
        "RtkStdLon": "0.01",
        "RtkStdLat": "0.02",
        "RtkStdHgt": "0.03",
        "Note": 'a "quoted" <value> & more',
    }
    out = insert_xmp(original, tags, make="DJI", model="FC6310R")
    assert original == before
    assert out[:4] == b"\xff\xd8\xff\xe1"
    assert out.endswith(b"\xff\xd9")
    decoded = cv2.imdecode(np.frombuffer(out, np.uint8), cv2.IMREAD_COLOR)
    assert decoded is not None and decoded.shape == (20, 32, 3)

    md = read_metadata(_write(tmp_path, out))
    assert dict(md.tags) == tags
    assert (md.make, md.model) == ("DJI", "FC6310R")
    assert (md.width_px, md.height_px) == (32, 20)
    assert (md.lat_deg, md.lon_deg, md.alt_m, md.rel_alt_m) == (38.9765, -76.4835, 131.44, 100.0)
    assert (md.gimbal_yaw_deg, md.gimbal_pitch_deg, md.gimbal_roll_deg) == (44.2, -90.0, 0.0)
    assert (md.flight_yaw_deg, md.flight_pitch_deg, md.flight_roll_deg) == (45.1, -1.2, 0.8)
    assert md.dewarp_data == DEWARP
    assert md.dewarp_flag == 0
    assert md.calibrated_focal_length_px == 3666.67
    assert (md.calibrated_optical_center_x_px, md.calibrated_optical_center_y_px) == (
        2736.0,
        1824.0,
    )
    assert md.rtk_flag == 50
    assert (md.rtk_std_lon_m, md.rtk_std_lat_m, md.rtk_std_hgt_m) == (0.01, 0.02, 0.03)

    packet = read_xmp_packet(out)
    assert packet is not None and 'drone-dji:GimbalYawDegree="+44.20"' in packet


def test_insert_xmp_replaces_existing_packet() -> None:
    once = insert_xmp(_tiny_jpeg(), {"GimbalYawDegree": "+1.00"}, make="A")
    twice = insert_xmp(once, {"GimbalYawDegree": "+2.00"})
    assert twice.count(b"<x:xmpmeta") == 1
    packet = read_xmp_packet(twice)
    assert packet is not None
    assert parse_dji_xmp(packet) == {"GimbalYawDegree": "+2.00"}


def test_insert_xmp_into_real_photo_keeps_exif(tmp_path: Path) -> None:
    data = _photo("DJI_0030.JPG").read_bytes()
    out = insert_xmp(data, {"GimbalYawDegree": "+10.00"})
    md = read_metadata(_write(tmp_path, out))
    assert md.gimbal_yaw_deg == 10.0 and md.alt_m is None
    assert md.model == "FC300S"  # from EXIF now that the XMP has no tiff:Model
    assert md.lat_deg == pytest.approx(46 + 50 / 60 + 32.2138 / 3600)


def test_insert_xmp_rejects_bad_input() -> None:
    with pytest.raises(PhotoError, match="not a JPEG"):
        insert_xmp(b"GIF89a....", {})
    with pytest.raises(MetadataError, match="tag name"):
        insert_xmp(_tiny_jpeg(), {"bad name": "1"})


# ----------------------------------------------------------------- bad files

def test_not_a_jpeg(tmp_path: Path) -> None:
    ok, png = cv2.imencode(".png", np.zeros((4, 4), np.uint8))
    assert ok
    path = _write(tmp_path, png.tobytes(), "image.png")
    with pytest.raises(PhotoError) as info:
        read_metadata(path)
    assert str(info.value) == f"{path}: not a JPEG file"
    with pytest.raises(PhotoError):
        jpeg_size(png.tobytes())
    assert read_xmp_packet(png.tobytes()) is None


def test_empty_and_missing_files(tmp_path: Path) -> None:
    with pytest.raises(PhotoError, match="not a JPEG"):
        read_metadata(_write(tmp_path, b"", "empty.jpg"))
    missing = tmp_path / "missing.jpg"
    with pytest.raises(PhotoError, match=r"missing\.jpg: cannot read file"):
        read_metadata(missing)
    with pytest.raises(PhotoError, match="cannot read file"):
        read_metadata(tmp_path)  # a directory


@pytest.mark.parametrize("keep", [0.5, 0.9, 0.01])
def test_truncated_jpeg(tmp_path: Path, keep: float) -> None:
    data = insert_xmp(_tiny_jpeg(64, 64), {"GimbalYawDegree": "+1.0"})
    cut = data[: max(3, int(len(data) * keep))]
    path = _write(tmp_path, cut, "cut.jpg")
    with pytest.raises(PhotoError, match=r"cut\.jpg: truncated JPEG") as info:
        read_metadata(path)
    assert "\n" not in str(info.value)


def test_truncated_real_photo(tmp_path: Path) -> None:
    data = _photo("DJI_0031.JPG").read_bytes()
    path = _write(tmp_path, data[: len(data) // 2], "half.jpg")
    with pytest.raises(PhotoError, match="truncated"):
        read_metadata(path)
    # the header segments are intact, so the size and the XMP can still be read
    assert jpeg_size(data[: len(data) // 2]) == (4000, 2250)
    assert read_xmp_packet(data[: len(data) // 2]) is not None


def test_extraneous_bytes_between_segments_are_skipped(tmp_path: Path) -> None:
    jpeg = insert_xmp(_tiny_jpeg(12, 6), {"GimbalPitchDegree": "-90.0"})
    i = jpeg.find(b"\xff\xdb")  # first quantisation table
    md = read_metadata(_write(tmp_path, jpeg[:i] + b"\x00\x00" + jpeg[i:]))
    assert (md.width_px, md.height_px, md.gimbal_pitch_deg) == (12, 6, -90.0)


def test_jpeg_size_sof_variants() -> None:
    jpeg = _tiny_jpeg(40, 30)
    assert jpeg_size(jpeg) == (40, 30)
    # a progressive frame header (SOF2) is accepted; DHT (C4) before it is skipped
    sof2 = bytearray(jpeg)
    i = sof2.find(b"\xff\xc0")
    sof2[i + 1] = 0xC2
    assert jpeg_size(bytes(sof2)) == (40, 30)
    with pytest.raises(PhotoError, match="no SOF"):
        jpeg_size(b"\xff\xd8\xff\xd9")


def test_photo_metadata_is_frozen_and_hashable() -> None:
    a = PhotoMetadata(path="x.jpg", lat_deg=1.0, tags={"A": "1"})
    b = PhotoMetadata(path="x.jpg", lat_deg=1.0, tags={"A": "2"})
    assert a == b and hash(a) == hash(b)
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.lat_deg = 2.0  # type: ignore[misc]


# ----------------------------------------------------------------- properties (hypothesis)
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from shoreviz.sources.metadata import _FLOAT_FIELDS, _INT_FIELDS  # noqa: E402  (the tags read_metadata parses)

_NUMERIC_TAGS = {t for tags in _FLOAT_FIELDS.values() for t in tags} | set(_INT_FIELDS.values())
_TAG_NAME = st.from_regex(r"\A[A-Za-z_][A-Za-z0-9_.\-]{0,24}\Z").filter(lambda n: n not in _NUMERIC_TAGS)


def _xml_char(c: str) -> bool:
    """A character XML 1.0 can carry (https://www.w3.org/TR/xml/#charsets)."""
    o = ord(c)
    return o in (0x9, 0xA, 0xD) or 0x20 <= o <= 0xD7FF or 0xE000 <= o <= 0xFFFD or o >= 0x10000


# any XML character, with the special ones (& < > " ' and whitespace) often
_TEXT = st.text(st.one_of(st.sampled_from('&<>"\' \t\n\r;=/:?'), st.characters().filter(_xml_char)), max_size=30)


def _signed(x: float, style: str) -> str:
    return {"fixed2": f"{x:+.2f}", "fixed8": f"{x:+.8f}", "repr": repr(x), "exp": f"{x:+.6e}", "g": f"{x:g}"}[style]


_STYLE = st.sampled_from(["fixed2", "fixed8", "repr", "exp", "g"])
_FLOAT_RANGE = {"lat_deg": 90.0, "lon_deg": 180.0}  # read_metadata rejects positions out of range


@st.composite
def _numeric_tags(draw):
    """drone-dji numeric tags as DJI writes them (signs, fixed or exponent notation) and the values they mean."""
    tags, want = {}, {}
    for field_name in draw(st.lists(st.sampled_from(sorted(_FLOAT_FIELDS)), unique=True, max_size=8)):
        bound = _FLOAT_RANGE.get(field_name, 1e6)
        x = draw(st.floats(-bound, bound, allow_nan=False))
        text = _signed(x, draw(_STYLE))
        tag = draw(st.sampled_from(_FLOAT_FIELDS[field_name]))
        if field_name == "lon_deg":  # one spelling only: DJI's wins when both are given
            tags.pop("GpsLongtitude", None), tags.pop("GpsLongitude", None)
        tags[tag] = text
        want[field_name] = float(text)
    for field_name in draw(st.lists(st.sampled_from(sorted(_INT_FIELDS)), unique=True, max_size=2)):
        n = draw(st.integers(-1000, 1000))
        text = draw(st.sampled_from([str(n), f"{n:+d}", f"{n}.0"]))
        tags[_INT_FIELDS[field_name]] = text
        want[field_name] = n
    return tags, want


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text_tags=st.dictionaries(_TAG_NAME, _TEXT, max_size=6), numeric=_numeric_tags(),
       make=st.none() | _TEXT, model=st.none() | _TEXT)
def test_xmp_write_read_round_trip(tmp_path: Path, text_tags, numeric, make, model) -> None:
    """insert_xmp then read_metadata / parse_dji_xmp gives back every tag: any XML text (special
    characters included), signed numbers in any notation, Make and Model. Values come back stripped of
    surrounding whitespace (parse_dji_xmp strips them)."""
    num_tags, want = numeric
    tags = {**text_tags, **num_tags}
    jpeg = insert_xmp(_tiny_jpeg(), tags, make=make, model=model)
    packet = read_xmp_packet(jpeg)
    assert packet is not None
    parsed = parse_dji_xmp(packet)
    expect = {k: v.strip() for k, v in tags.items()}
    for key, value in (("tiff:Make", make), ("tiff:Model", model)):
        if value is not None:
            expect[key] = value.strip()
    assert parsed == expect

    path = tmp_path / "xmp.jpg"
    path.write_bytes(jpeg)
    md = read_metadata(path)
    assert dict(md.tags) == {k: v.strip() for k, v in tags.items()}
    assert md.make == ((make or "").strip() or None) and md.model == ((model or "").strip() or None)
    for field_name in [*_FLOAT_FIELDS, *_INT_FIELDS]:
        assert getattr(md, field_name) == want.get(field_name), field_name
    assert md.dewarp_data == (tags.get("DewarpData", "").strip() or None)
    assert (md.width_px, md.height_px) == (16, 8)
