"""Finding the bob in a frame: a colour model, its automatic choice, and the sub-pixel centre.

Colour model
------------
The bob is a blob of one colour: a Gaussian in CIE L*a*b* (OpenCV's 8-bit Lab) with mean
``mu`` and covariance ``Sigma``. A pixel's squared Mahalanobis distance ``d2`` to it decides:
below :data:`D2_FULL` it is bob, above :data:`D2_NONE` it is not, and in between it counts
partly (linearly), which keeps the centre sub-pixel on the blob's soft edge. Shading spreads
the ball's lightness much more than its hue, and ``Sigma`` learns that.

Automatic choice (:func:`choose_colour`)
----------------------------------------
From up to :data:`AUTO_SAMPLES` frames spread over the first :data:`AUTO_SECONDS` s (over the
first :data:`AUTO_SECONDS_LONG` s when nothing moves in those, e.g. a motion that starts as
a bounce seen from below; at about
320 pixels wide): the background is the per-pixel median of those frames; in each frame the
largest connected region that differs from it is the moving bob (the spring is a thin line
and vanishes at that scale); the pooled colours of those regions' cores give ``mu`` and
``Sigma``. ``--bob-color R,G,B`` gives ``mu`` instead, with a fixed spread
(:data:`GIVEN_COLOUR_SIGMA`).

Per frame (:class:`BobDetector`)
--------------------------------
A window around the position predicted from the last two (constant velocity) is searched;
when the bob is not there, the whole frame (or ``--roi``) at reduced size. The connected
region of bob pixels nearest the prediction is taken; its centre is the ``d2``-weighted first
moment over the region's box. Per-frame quality: the region's area against the running
median, its roundness ``sqrt(l_min / l_max)`` of the weighted second moments (1 for a disc,
lower when blurred or covered) and its contrast, the Lab distance between the blob and a ring
around it. A region whose area is off by more than a factor :data:`AREA_FACTOR`, whose
roundness is below :data:`MIN_ROUNDNESS` or whose contrast is below :data:`MIN_CONTRAST` is
rejected; a frame without a region has no bob. Neither is given a position.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import InputError

__all__ = ["BobDetector", "ColourModel", "Detection", "choose_colour", "reduced"]

#: Squared Mahalanobis distances: full weight below, none above.
D2_FULL = 9.0
D2_NONE = 25.0
#: Spread (Lab units: L, a, b) around a colour given with ``--bob-color``.
GIVEN_COLOUR_SIGMA = (40.0, 9.0, 9.0)
#: Frames and seconds sampled for the automatic colour choice.
AUTO_SAMPLES = 24
AUTO_SECONDS = 3.0
#: The span (s) looked at when nothing moves in the first :data:`AUTO_SECONDS`.
AUTO_SECONDS_LONG = 60.0
#: Rejection limits of a found region.
AREA_FACTOR = 3.0
MIN_ROUNDNESS = 0.35
MIN_CONTRAST = 8.0


@dataclass(frozen=True)
class ColourModel:
    """The bob's colour: Lab mean (3,) and inverse covariance (3, 3) (OpenCV 8-bit Lab)."""

    mean: NDArray[np.float64]
    inv_cov: NDArray[np.float64]
    source: str  # "auto" or "given"

    @property
    def bgr(self) -> tuple[int, int, int]:
        """The mean colour as 8-bit BGR."""
        import cv2

        lab = np.clip(np.round(self.mean), 0, 255).astype(np.uint8).reshape(1, 1, 3)
        b, g, r = cv2.cvtColor(lab, cv2.COLOR_Lab2BGR)[0, 0]
        return int(b), int(g), int(r)

    def d2(self, bgr: NDArray[np.uint8]) -> NDArray[np.float32]:
        """Squared Mahalanobis distance of each pixel of a BGR image ``(h, w, 3)``."""
        return self.d2_and_lab(bgr)[0]

    def d2_and_lab(self, bgr: NDArray[np.uint8]) -> tuple[NDArray[np.float32], NDArray]:
        """:meth:`d2` and the image in Lab (``uint8``, for the contrast)."""
        import cv2

        lab8 = cv2.cvtColor(bgr, cv2.COLOR_BGR2Lab)
        # whitened: z = L^T (lab - mean) with inv_cov = L L^T, so d2 = |z|^2
        z = cv2.transform(lab8.astype(np.float32), self._whiten, None)
        return cv2.multiply(z, z).sum(axis=2), lab8

    @property
    def _whiten(self) -> NDArray[np.float32]:
        w = self.__dict__.get("_w")
        if w is None:
            L = np.linalg.cholesky(self.inv_cov)
            w = np.hstack([L.T, -(L.T @ self.mean)[:, None]]).astype(np.float32)
            object.__setattr__(self, "_w", w)
        return w

    @classmethod
    def from_rgb(cls, rgb: tuple[int, int, int]) -> ColourModel:
        import cv2

        bgr = np.array([[[rgb[2], rgb[1], rgb[0]]]], np.uint8)
        mean = cv2.cvtColor(bgr, cv2.COLOR_BGR2Lab)[0, 0].astype(float)
        cov = np.diag(np.square(GIVEN_COLOUR_SIGMA))
        return cls(mean, np.linalg.inv(cov), "given")


_DISC5 = np.array(
    [[0, 1, 1, 1, 0], [1, 1, 1, 1, 1], [1, 1, 1, 1, 1], [1, 1, 1, 1, 1], [0, 1, 1, 1, 0]], np.uint8
)
_DISC3 = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], np.uint8)


def _scale_for(width: int) -> int:
    return max(1, round(width / 320))


def reduced(frame: NDArray[np.uint8], roi: tuple[int, int, int, int] | None) -> NDArray[np.uint8]:
    """``frame`` cut to ``roi`` and reduced to about 320 px wide (for :func:`choose_colour`)."""
    import cv2

    if roi is not None:
        x, y, w, h = roi
        frame = frame[y : y + h, x : x + w]
    k = _scale_for(frame.shape[1])
    if k == 1:
        return frame.copy()
    return cv2.resize(frame, None, fx=1 / k, fy=1 / k, interpolation=cv2.INTER_AREA)


def choose_colour(frames: list[NDArray[np.uint8]], long: bool = False) -> ColourModel:
    """The colour model of the moving blob in ``frames`` (reduced by :func:`reduced`; module
    docstring; ``long``: they span the first :data:`AUTO_SECONDS_LONG` s); raises
    :class:`InputError` when nothing moves."""
    import cv2

    if len(frames) < 3:
        raise InputError(
            "the clip is too short to choose the bob's colour (fewer than 3 frames in its first "
            f"{AUTO_SECONDS:g} s); give --bob-color R,G,B"
        )
    stack = np.stack(frames).astype(np.int16)
    bg = np.median(stack, axis=0)
    pixels = []
    for img in stack:
        diff = np.abs(img - bg).sum(axis=2)
        mask = (diff > 60).astype(np.uint8)
        # an opening removes the thin spring (and edges of the texture) and keeps the ball
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, _DISC5)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if n < 2:
            continue
        best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        if stats[best, cv2.CC_STAT_AREA] < 4:
            continue
        core = cv2.erode((labels == best).astype(np.uint8), _DISC3).astype(bool)
        if core.sum() < 2:
            core = labels == best
        pixels.append(img[core].astype(np.uint8))
    if sum(p.shape[0] for p in pixels) < 20 or len(pixels) < max(3, len(frames) // 3):
        span = AUTO_SECONDS_LONG if long else AUTO_SECONDS
        raise InputError(
            f"no moving bob found in the first {span:g} s ({len(frames)} frames "
            "sampled): nothing moves against the background; give --bob-color R,G,B (and "
            "--roi X,Y,W,H) or check that the clip shows the swinging bob"
        )
    allpx = np.concatenate(pixels).reshape(-1, 1, 3)
    lab = cv2.cvtColor(allpx, cv2.COLOR_BGR2Lab).reshape(-1, 3).astype(float)
    mean = np.median(lab, axis=0)
    # a robust covariance: the central half of the pixels by distance from the median (the
    # rest are the blob's edge, mixed with the background and the spring), doubled for the
    # trimmed tails
    d = np.sum(((lab - mean) / (1.4826 * np.median(np.abs(lab - mean), axis=0) + 1.0)) ** 2, axis=1)
    core = lab[d <= np.quantile(d, 0.5)]
    cov = 2.0 * np.cov(core.T) + np.diag([16.0, 4.0, 4.0])
    return ColourModel(mean, np.linalg.inv(cov), "auto")


@dataclass(frozen=True)
class Detection:
    """One frame's bob: centre (px, sub-pixel), area (px^2), roundness, contrast, quality."""

    u: float
    v: float
    area: float
    roundness: float
    contrast: float
    quality: float
    accepted: bool


class BobDetector:
    """Finds the bob frame after frame (module docstring).

    Parameters
    ----------
    colour : ColourModel
    width, height : int
        Frame size, px.
    roi : (x, y, w, h), optional
        Only this rectangle is searched.
    """

    def __init__(
        self,
        colour: ColourModel,
        width: int,
        height: int,
        roi: tuple[int, int, int, int] | None = None,
    ) -> None:
        self.colour = colour
        self.width, self.height = width, height
        self.roi = roi or (0, 0, width, height)
        self.areas: deque[float] = deque(maxlen=51)
        self.last: list[tuple[float, float, float]] = []  # (t, u, v) of the last two found
        self.background_frames = 0  # frames where the colour covered the searched image
        self.scale = _scale_for(self.roi[2])

    # ------------------------------------------------------------------ search
    def _median_area(self) -> float | None:
        return float(np.median(self.areas)) if len(self.areas) >= 3 else None

    def _prediction(self, t: float) -> tuple[float, float, float] | None:
        """Predicted centre and search half-width, px (None: search everywhere)."""
        if not self.last:
            return None
        ta, ua, va = self.last[-1]
        if len(self.last) == 2 and t - ta < 0.5:
            tb, ub, vb = self.last[0]
            dt = ta - tb
            vu, vv = ((ua - ub) / dt, (va - vb) / dt) if dt > 0 else (0.0, 0.0)
        else:
            vu = vv = 0.0
        h = t - ta
        if h > 0.5:
            return None
        area = self._median_area() or 400.0
        radius = math.sqrt(area / math.pi)
        # the prediction errs by the change of velocity over one frame (a few px for a lab swing)
        half = 2.0 * radius + 8.0 + 0.25 * math.hypot(vu, vv) * h
        return ua + vu * h, va + vv * h, half

    def _clip_box(self, x0: float, y0: float, x1: float, y1: float) -> tuple[int, int, int, int]:
        rx, ry, rw, rh = self.roi
        return (
            max(int(x0), rx),
            max(int(y0), ry),
            min(math.ceil(x1), rx + rw),
            min(math.ceil(y1), ry + rh),
        )

    def _coarse(self, frame: NDArray[np.uint8]) -> tuple[float, float] | None:
        """Centre of the best bob region in the reduced whole frame (or ROI), px."""
        import cv2

        rx, ry, rw, rh = self.roi
        k = self.scale
        img = frame[ry : ry + rh, rx : rx + rw]
        if k > 1:
            img = cv2.resize(img, None, fx=1 / k, fy=1 / k, interpolation=cv2.INTER_AREA)
        mask = (self.colour.d2(img) < D2_FULL).astype(np.uint8)
        n, _, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if n < 2:
            return None
        areas = stats[1:, cv2.CC_STAT_AREA].astype(float) * k * k
        # a region over half the searched image, or across all of it, is the background (a
        # --bob-color of the wall or floor), never the bob: its centre is the frame's centre
        h, w = mask.shape
        spans = (stats[1:, cv2.CC_STAT_WIDTH] >= w) & (stats[1:, cv2.CC_STAT_HEIGHT] >= h)
        background = spans | (stats[1:, cv2.CC_STAT_AREA] > 0.5 * w * h)
        if background.any():
            self.background_frames += 1
        if background.all():
            return None
        med = self._median_area()
        if med is None:
            score = areas
        else:
            score = -np.abs(np.log(np.maximum(areas, 1.0) / med))
        score = np.where(background, -np.inf, score)
        i = int(np.argmax(score))
        if areas[i] < 3.0:
            return None
        return rx + (cents[1 + i, 0] + 0.5) * k - 0.5, ry + (cents[1 + i, 1] + 0.5) * k - 0.5

    # ------------------------------------------------------------------ measure
    def detect(self, t: float, frame: NDArray[np.uint8]) -> Detection | None:
        """The bob in ``frame`` (time ``t``, s), or None when no region of its colour is there."""
        pred = self._prediction(t)
        det = None
        if pred is not None:
            det = self._measure(frame, pred[0], pred[1], pred[2])
        if det is None:
            found = self._coarse(frame)
            if found is None:
                return None
            med = self._median_area() or 400.0
            half = 3.0 * math.sqrt(med / math.pi) + 8.0 + 2.0 * self.scale
            det = self._measure(frame, found[0], found[1], half)
            if det is None:
                return None
        if det.accepted:
            self.areas.append(det.area)
            self.last = [*self.last[-1:], (t, det.u, det.v)]
        return det

    def _measure(
        self, frame: NDArray[np.uint8], uc: float, vc: float, half: float
    ) -> Detection | None:
        import cv2

        x0, y0, x1, y1 = self._clip_box(uc - half, vc - half, uc + half + 1, vc + half + 1)
        if x1 - x0 < 3 or y1 - y0 < 3:
            return None
        crop = frame[y0:y1, x0:x1]
        d2, lab = self.colour.d2_and_lab(crop)
        mask = (d2 < D2_FULL).astype(
            np.uint8
        )  # the core: a dark spring next to a shaded limb stays out
        n, labels, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if n < 2:
            return None
        # the region nearest the expected centre, among those of a plausible size
        du = cents[1:, 0] + x0 - uc
        dv = cents[1:, 1] + y0 - vc
        areas = stats[1:, cv2.CC_STAT_AREA].astype(float)
        med = self._median_area()
        dist = np.hypot(du, dv)
        if med is not None:
            dist = dist + 5.0 * np.abs(np.log(np.maximum(areas, 1.0) / med)) * math.sqrt(med)
        else:
            dist = dist - 0.5 * np.sqrt(areas)
        i = 1 + int(np.argmin(dist))
        bx, by, bw, bh = stats[i, :4]
        pad = 2
        sx0, sy0 = max(bx - pad, 0), max(by - pad, 0)
        sx1, sy1 = min(bx + bw + pad, crop.shape[1]), min(by + bh + pad, crop.shape[0])
        region = cv2.dilate((labels[sy0:sy1, sx0:sx1] == i).astype(np.uint8), np.ones((3, 3)))
        w = np.clip((D2_NONE - d2[sy0:sy1, sx0:sx1]) / (D2_NONE - D2_FULL), 0.0, 1.0)
        w *= region
        m = cv2.moments(w.astype(np.float32))
        if m["m00"] <= 0:
            return None
        cu, cv_ = m["m10"] / m["m00"], m["m01"] / m["m00"]
        mu20, mu02, mu11 = m["mu20"] / m["m00"], m["mu02"] / m["m00"], m["mu11"] / m["m00"]
        tr, det = mu20 + mu02, mu20 * mu02 - mu11 * mu11
        disc = math.sqrt(max(tr * tr / 4.0 - det, 0.0))
        lmax, lmin = tr / 2.0 + disc, max(tr / 2.0 - disc, 0.0)
        roundness = math.sqrt(lmin / lmax) if lmax > 0 else 0.0
        area = float(m["m00"])
        contrast = self._contrast(lab, labels == i, stats[i, :4])
        med = self._median_area()
        area_ok = med is None or (med / AREA_FACTOR <= area <= med * AREA_FACTOR)
        size_q = 1.0 if med is None else min(area / med, med / area)
        quality = roundness * size_q * min(1.0, contrast / (4.0 * MIN_CONTRAST))
        accepted = area_ok and roundness >= MIN_ROUNDNESS and contrast >= MIN_CONTRAST
        return Detection(
            u=x0 + sx0 + cu,
            v=y0 + sy0 + cv_,
            area=area,
            roundness=roundness,
            contrast=contrast,
            quality=float(quality),
            accepted=bool(accepted),
        )

    @staticmethod
    def _contrast(lab: NDArray[np.uint8], inside: NDArray[np.bool_], box: NDArray) -> float:
        """Lab distance between the blob's mean colour and a ring 2-3 px around it."""
        import cv2

        bx, by, bw, bh = (int(v) for v in box)
        x0, y0 = max(bx - 4, 0), max(by - 4, 0)
        x1, y1 = min(bx + bw + 4, lab.shape[1]), min(by + bh + 4, lab.shape[0])
        ins = inside[y0:y1, x0:x1].astype(np.uint8)
        ring = cv2.dilate(ins, np.ones((7, 7), np.uint8)) - cv2.dilate(ins, np.ones((3, 3)))
        if not ring.any() or not ins.any():
            return 0.0
        sub = lab[y0:y1, x0:x1].astype(np.float32)
        a = sub[ins.astype(bool)].mean(axis=0)
        b = sub[ring.astype(bool)].mean(axis=0)
        return float(np.linalg.norm(a - b))
