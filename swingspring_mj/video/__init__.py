"""The video path: reading a filmed spring, finding its bob, mapping pixels to metres.

``swingspring track`` (:func:`swingspring_mj.video.track_video`) and ``swingspring calibrate``
(:func:`swingspring_mj.video.calibrate_images`) are built from these modules. Needs OpenCV
(``opencv-python-headless``, the ``track`` extra).
"""

from __future__ import annotations

from swingspring_mj._lazy import lazy_namespace

_EXPORTS = {
    "VideoReader": "swingspring_mj.video._reader",
    "ColourModel": "swingspring_mj.video._detect",
    "BobDetector": "swingspring_mj.video._detect",
    "PixelMap": "swingspring_mj.video._mapping",
    "pixel_map": "swingspring_mj.video._mapping",
    "read_plane_points": "swingspring_mj.video._mapping",
    "CameraCalibration": "swingspring_mj.video._calibration",
    "calibrate_images": "swingspring_mj.video._calibration",
    "load_calibration": "swingspring_mj.video._calibration",
    "TrackResult": "swingspring_mj.video._track",
    "track_video": "swingspring_mj.video._track",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
