"""Camera files in the field's conventions (``--camera FILE``), read into one camera model.

Every reader returns the keyword arguments of :class:`shoreviz.cameras.frame.FrameCamera`:
focal lengths in pixels and the principal point as an *offset from the image centre*
``(W/2, H/2)`` in OpenCV pixel coordinates (pixel (0, 0)'s centre at (0, 0)). The file says
which convention it is in; the conventions differ in exactly the two places that are easy to
get wrong, the principal point's origin and the focal length's unit:

=====================  =======================================  ====================================
convention             principal point                          focal length
=====================  =======================================  ====================================
(none; ``centre``)     ``cx``, ``cy``: offsets from W/2, H/2     ``fx``, ``fy`` in pixels
                       (DJI DewarpData's form; the project's
                       JSON without a ``convention`` key)
``opencv``             ``cx``, ``cy``: absolute pixels           ``fx``, ``fy`` in pixels
                       (OpenCV's camera matrix, COLMAP)
``opensfm``            ``c_x``, ``c_y``: normalised by           ``focal`` or ``focal_x``/``focal_y``
(``cameras.json``,     max(W, H), from the image's geometric     normalised by max(W, H)
a ``projection_type``  centre ((W-1)/2, (H-1)/2)
key names it)
``orthority``          ``cx``, ``cy``: OpenSfM's normalised      ``focal_len`` normalised by max(W, H),
(interior YAML,        coordinates                               or in ``sensor_size``'s unit
a ``type`` key)
=====================  =======================================  ====================================

A DJI DewarpData string in a text file is the ``centre`` convention. A camera whose image size
differs from the photo's, or whose principal point would lie outside the middle half of the
image, is an error naming the file: the second is what a file in one convention read as
another looks like (2000/1125 given as centre offsets of a 4000x2250 photo put the principal
point in the corner).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from ..cameras.frame import DIST_NAMES, parse_dewarp_data
from ..errors import CameraError

__all__ = ["CONVENTIONS", "read_camera_file"]

CONVENTIONS = ("centre", "opencv", "opensfm", "orthority")

_CENTRE_KEYS = {
    "width_px": ("width_px", "width", "w"),
    "height_px": ("height_px", "height", "h"),
    "fx_px": ("fx_px", "fx"),
    "fy_px": ("fy_px", "fy"),
    "cx_px": ("cx_px", "cx"),
    "cy_px": ("cy_px", "cy"),
    **{k: (k,) for k in DIST_NAMES},
    "image_is_undistorted": ("image_is_undistorted", "undistorted"),
}
_OPENSFM_MODELS = ("perspective", "simple_radial", "radial", "brown")
_ORTHORITY_TYPES = ("pinhole", "brown", "opencv")


def read_camera_file(path: str | Path, image_size_px: tuple[int, int] | None = None) -> dict:
    """The FrameCamera keyword arguments of a camera file (see the module's table).

    ``image_size_px`` (width, height): the photo's size, which a file without a size takes and
    a file with another size is refused for.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8-sig").strip()
    except (OSError, UnicodeDecodeError) as e:
        raise CameraError(f"{p}: cannot read camera file ({e.__class__.__name__})") from None
    if p.suffix.lower() in (".yaml", ".yml"):
        data = _load_yaml(p, text)
    elif text.startswith("{"):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as e:
            raise CameraError(f"{p}: camera file is not valid JSON ({e.msg} at line {e.lineno})") from None
    else:
        return _checked(p, parse_dewarp_data(text, source=str(p)), image_size_px)
    if not isinstance(data, dict):
        raise CameraError(f"{p}: camera file must hold a JSON (or YAML) object")
    data = _one_camera(p, data, image_size_px)
    convention = _convention(p, data)
    if convention == "opensfm":
        kw = _from_normalised(p, data, image_size_px, focal=("focal_x", "focal_y", "focal"), centre=("c_x", "c_y"),
                              size=("width", "height"))
    elif convention == "orthority":
        kw = _from_orthority(p, data, image_size_px)
    else:
        kw = _from_pixels(p, data, absolute=convention == "opencv", image_size_px=image_size_px)
    return _checked(p, kw, image_size_px)


def _load_yaml(p: Path, text: str):
    import yaml  # PyYAML: orthority's interior files

    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise CameraError(f"{p}: camera file is not valid YAML ({str(e).splitlines()[0]})") from None


def _one_camera(p: Path, data: dict, image_size_px) -> dict:
    """A file of several named cameras (OpenSfM, orthority): the one of the photo's size."""
    if data and all(isinstance(v, dict) for v in data.values()) and not any(
            k in data for k in ("fx", "fx_px", "convention", "projection_type", "type")):
        cams = list(data.items())
        if len(cams) > 1 and image_size_px is not None:
            fits = [(k, v) for k, v in cams if _size_of(v) in (None, tuple(image_size_px))]
            cams = fits or cams
        if len(cams) != 1:
            raise CameraError(f"{p}: the file holds {len(cams)} cameras ({', '.join(str(k) for k, _ in cams)}); "
                              "give a file with the photo's camera only")
        return dict(cams[0][1])
    return data


def _size_of(cam: dict) -> tuple[int, int] | None:
    if "im_size" in cam:
        return tuple(int(x) for x in cam["im_size"])  # type: ignore[return-value]
    if "width" in cam and "height" in cam:
        return int(cam["width"]), int(cam["height"])
    return None


def _convention(p: Path, data: dict) -> str:
    if "convention" in data:
        c = str(data["convention"]).strip().lower()
        if c in ("centre", "center", "dji"):
            return "centre"
        if c not in CONVENTIONS:
            raise CameraError(f"{p}: unknown camera convention {data['convention']!r} "
                              f"(one of {', '.join(CONVENTIONS)})")
        return c
    if "projection_type" in data:
        if data["projection_type"] not in _OPENSFM_MODELS:
            raise CameraError(f"{p}: OpenSfM projection_type {data['projection_type']!r} is not a frame camera "
                              f"this reads ({', '.join(_OPENSFM_MODELS)})")
        return "opensfm"
    if "type" in data and "focal_len" in data:
        if str(data["type"]) not in _ORTHORITY_TYPES:
            raise CameraError(f"{p}: orthority camera type {data['type']!r} is not one this reads "
                              f"({', '.join(_ORTHORITY_TYPES)})")
        return "orthority"
    return "centre"


def _number(p: Path, data: dict, key: str) -> float:
    try:
        x = float(data[key])
    except (TypeError, ValueError):
        raise CameraError(f"{p}: camera value {key!r} is not a number: {data[key]!r}") from None
    if not math.isfinite(x):
        raise CameraError(f"{p}: camera value {key!r} is not finite")
    return x


def _size(p: Path, data_size: tuple[int, int] | None, image_size_px) -> tuple[int, int]:
    size = data_size or (tuple(image_size_px) if image_size_px else None)
    if size is None:
        raise CameraError(f"{p}: this convention needs the image size: give width and height in the file")
    return int(size[0]), int(size[1])


def _distortion(p: Path, data: dict) -> dict:
    return {k: _number(p, data, k) for k in DIST_NAMES if k in data}


def _from_pixels(p: Path, data: dict, absolute: bool, image_size_px) -> dict:
    out: dict = {}
    for key, aliases in _CENTRE_KEYS.items():
        for a in aliases:
            if a in data:
                out[key] = bool(data[a]) if key == "image_is_undistorted" else _number(p, data, a)
                break
    if "dewarp_data" in data:
        out = {**parse_dewarp_data(str(data["dewarp_data"]), source=str(p)), **out}
    for key in ("width_px", "height_px"):
        if key in out:
            out[key] = int(out[key])
    missing = [k[:2] for k in ("fx_px", "fy_px") if k not in out]
    if missing:
        raise CameraError(f"{p}: camera file lacks {', '.join(missing)}")
    if absolute:
        w, h = _size(p, (out["width_px"], out["height_px"]) if "width_px" in out and "height_px" in out else None,
                     image_size_px)
        out.update(width_px=w, height_px=h, cx_px=out.get("cx_px", w / 2.0) - w / 2.0,
                   cy_px=out.get("cy_px", h / 2.0) - h / 2.0)
    return out


def _from_normalised(p: Path, data: dict, image_size_px, focal: tuple[str, str, str], centre: tuple[str, str],
                     size: tuple[str, str]) -> dict:
    w, h = _size(p, (int(data[size[0]]), int(data[size[1]])) if size[0] in data and size[1] in data else None,
                 image_size_px)
    s = float(max(w, h))
    fx_key, fy_key, f_key = focal
    if fx_key in data:
        fx, fy = _number(p, data, fx_key), _number(p, data, fy_key if fy_key in data else fx_key)
    elif f_key in data:
        fx = fy = _number(p, data, f_key)
    else:
        raise CameraError(f"{p}: camera file lacks the focal length ({f_key} or {fx_key}, {fy_key})")
    cx = _number(p, data, centre[0]) if centre[0] in data else 0.0
    cy = _number(p, data, centre[1]) if centre[1] in data else 0.0
    # normalised (0, 0) is the image's geometric centre, pixel ((W-1)/2, (H-1)/2): half a pixel before W/2
    return {"width_px": w, "height_px": h, "fx_px": fx * s, "fy_px": fy * s, "cx_px": cx * s - 0.5,
            "cy_px": cy * s - 0.5, **_distortion(p, data)}


def _from_orthority(p: Path, data: dict, image_size_px) -> dict:
    try:
        w, h = (int(x) for x in data["im_size"])
    except (KeyError, TypeError, ValueError):
        raise CameraError(f"{p}: orthority camera needs im_size: [width, height]") from None
    f = data["focal_len"]
    fx, fy = (f, f) if not isinstance(f, (list, tuple)) else (f[0], f[1])
    flat = {"width": w, "height": h, "focal_x": fx, "focal_y": fy, "c_x": data.get("cx", 0.0),
            "c_y": data.get("cy", 0.0), **{k: data[k] for k in DIST_NAMES if k in data}}
    if "sensor_size" in data:  # focal_len in the sensor's unit: normalise by the sensor's larger side
        sw, sh = (float(x) for x in data["sensor_size"])
        flat["focal_x"], flat["focal_y"] = float(fx) / max(sw, sh), float(fy) / max(sw, sh)
    return _from_normalised(p, flat, image_size_px, focal=("focal_x", "focal_y", "focal"), centre=("c_x", "c_y"),
                            size=("width", "height"))


def _checked(p: Path, kw: dict, image_size_px) -> dict:
    """The camera fits the photo: its size (when both are known) and a principal point in the
    middle half of the image (what a file read in the wrong convention fails)."""
    if image_size_px is not None:
        w, h = int(image_size_px[0]), int(image_size_px[1])
        if "width_px" in kw and "height_px" in kw and (kw["width_px"], kw["height_px"]) != (w, h):
            raise CameraError(f"{p}: the camera is for {kw['width_px']}x{kw['height_px']} images but the photo is "
                              f"{w}x{h}")
        kw.setdefault("width_px", w)
        kw.setdefault("height_px", h)
    if "width_px" in kw and "height_px" in kw:
        cx, cy = kw.get("cx_px", 0.0), kw.get("cy_px", 0.0)
        if abs(cx) > kw["width_px"] / 4 or abs(cy) > kw["height_px"] / 4:
            raise CameraError(
                f"{p}: the principal point lies {cx:+.0f}, {cy:+.0f} px from the image centre, outside the middle "
                "half of the image: without a \"convention\" key cx, cy are offsets from the centre (DJI "
                "DewarpData's form); for absolute pixels add \"convention\": \"opencv\"")
    return kw
