"""State codes: a design and a pose in one short, URL-safe string (the app's share links).

A code is ``1.`` followed by the unpadded base64url of the zlib-compressed JSON
``{"design": <design file fields>, "pose": [x, y, z, roll, pitch, yaw]}`` (design unit and
radians, shortest round-tripping decimals), with ``"tool": {"tcp", "orientation", "pivot"}``
when a tool frame is set, so a state round-trips exactly.  Reading refuses
with a ``ValueError`` anything else: a code longer than :data:`MAX_CODE`, one that expands
beyond :data:`MAX_JSON`, or one that does not hold a valid design and six finite numbers.
"""

from __future__ import annotations

import base64
import binascii
import json
import math
import zlib

import numpy as np

from ..model.design import Design
from ..model.toolframe import ToolFrame
from .designfile import design_from_dict, design_to_dict

PREFIX = "1."
#: Longest code read (characters): a general geometry fits in well under a tenth of it.
MAX_CODE = 16_384
#: Largest JSON text a code may expand to (bytes).
MAX_JSON = 65_536
_FIELDS = {"design", "pose", "tool"}


def encode_state(design: Design, pose, tool: ToolFrame | None = None) -> str:
    """The code of ``design`` at ``pose`` (6,) (design unit, radians), with the tool frame
    ``tool`` of the pose sliders when one is set."""
    pose = np.asarray(pose, dtype=float)
    if pose.shape != (6,) or not np.all(np.isfinite(pose)):
        raise ValueError("a pose is six finite numbers")
    data = {"design": design_to_dict(design), "pose": [float(v) for v in pose]}
    if tool is not None:
        data["tool"] = tool.as_dict()
    text = json.dumps(data, separators=(",", ":"))
    packed = base64.urlsafe_b64encode(zlib.compress(text.encode("utf-8"), 9))
    return PREFIX + packed.decode("ascii").rstrip("=")


def decode_state(code: str) -> tuple[Design, np.ndarray, ToolFrame | None]:
    """The design, pose (6,) and tool frame (None for none) of a code made by
    :func:`encode_state`."""
    code = str(code).strip()
    if len(code) > MAX_CODE:
        raise ValueError(f"a state code is at most {MAX_CODE} characters")
    if not code.startswith(PREFIX):
        raise ValueError("not a hybridpm state code (it starts with 1.)")
    body = code[len(PREFIX) :]
    try:
        packed = base64.urlsafe_b64decode(body + "=" * (-len(body) % 4))
        inflater = zlib.decompressobj()
        text = inflater.decompress(packed, MAX_JSON)
        if inflater.unconsumed_tail:
            raise ValueError(f"a state code expands to at most {MAX_JSON} bytes")
        data = json.loads(text.decode("utf-8"))
    except (binascii.Error, zlib.error, UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise ValueError(f"not a readable state code ({exc})") from None
    if not isinstance(data, dict) or not {"design", "pose"} <= set(data) <= _FIELDS:
        raise ValueError("a state code holds a design, a pose and maybe a tool frame")
    if not isinstance(data["design"], dict):
        raise ValueError("the design of a state code must be an object")
    design = design_from_dict(data["design"])
    pose = data["pose"]
    if (
        not isinstance(pose, list)
        or len(pose) != 6
        or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in pose
        )
    ):
        raise ValueError("the pose of a state code must be six finite numbers")
    tool = ToolFrame.from_dict(data["tool"]) if "tool" in data else None
    return design, np.array(pose, dtype=float), tool
