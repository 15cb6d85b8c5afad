"""Peaks of a 1-D series by distance and prominence, as :func:`scipy.signal.find_peaks` finds
them (same peaks, same order, same ties), in numpy: ``scipy.signal`` takes 1.4-1.8 s of CPU
and 80 MB to import (it imports ``scipy.stats``), more than the windowed measurement of 2M
samples spends on anything but its fits, and the maxima of an envelope are all it needs.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["find_peaks"]


def _local_maxima(x: NDArray) -> NDArray:
    """Indices of the local maxima of ``x``: a run of equal samples with a smaller sample on
    each side (the middle of the run, rounded down); the first and last samples are none."""
    if x.size < 3:
        return np.zeros(0, dtype=np.intp)
    # runs of equal values: their starts, ends and values
    starts = np.concatenate(([0], np.flatnonzero(x[1:] != x[:-1]) + 1))
    ends = np.append(starts[1:] - 1, x.size - 1)
    v = x[starts]
    # a run that is higher than both neighbouring runs; the first and last runs touch the ends
    inner = np.flatnonzero((v[1:-1] > v[:-2]) & (v[1:-1] > v[2:])) + 1
    return (starts[inner] + ends[inner]) // 2


def _by_distance(peaks: NDArray, priority: NDArray, distance: float) -> NDArray:
    """Mask of the peaks kept when, highest first, each removes the lower ones closer than
    ``distance`` samples (rounded up)."""
    near = math.ceil(distance)
    keep = np.ones(peaks.size, dtype=bool)
    # np.argsort with its default kind, as scipy does: ties resolved the same way
    for j in np.argsort(priority)[::-1]:
        if not keep[j]:
            continue
        k = j - 1
        while k >= 0 and peaks[j] - peaks[k] < near:
            keep[k] = False
            k -= 1
        k = j + 1
        while k < peaks.size and peaks[k] - peaks[j] < near:
            keep[k] = False
            k += 1
    return keep


def _tables(x: NDArray, reduce: np.ufunc) -> list[NDArray]:
    """Sparse table of ``reduce`` (``np.maximum`` or ``np.minimum``): level ``j`` holds the
    reduction of ``x[i : i + 2**j]`` at ``i`` (NaN propagates)."""
    levels = [x]
    while (1 << len(levels)) <= x.size:
        prev, h = levels[-1], 1 << (len(levels) - 1)
        levels.append(reduce(prev[:-h], prev[h:]))
    return levels


def _range_min(mins: list[NDArray], a: NDArray, b: NDArray) -> NDArray:
    """``min(x[a:b])`` for each pair (``b > a``) from the table of minima."""
    j = np.frexp(b - a)[1] - 1  # floor(log2(b - a)), exactly
    out = np.empty(a.size)
    for level in np.unique(j):
        sel = j == level
        m, h = mins[level], 1 << int(level)
        out[sel] = np.minimum(m[a[sel]], m[b[sel] - h])
    return out


def _stops(maxs: list[NDArray], peaks: NDArray, step: int) -> NDArray:
    """For each peak the nearest index in the direction ``step`` (+-1) whose sample is not at
    most the peak's (a higher sample or NaN), or one past the end (-1 or ``x.size``)."""
    n = maxs[0].size
    top = maxs[0][peaks]
    pos = peaks.copy()  # the samples from pos (exclusive) to the peak are all at most top
    for level in range(len(maxs) - 1, -1, -1):
        m, h = maxs[level], 1 << level
        if step > 0:  # can the block x[pos + 1 : pos + 1 + h] be passed?
            ok = pos + h < n
            idx = np.where(ok, pos + 1, 0)
        else:  # ... the block x[pos - h : pos]?
            ok = pos - h >= 0
            idx = np.where(ok, pos - h, 0)
        ok &= m[idx] <= top
        pos = np.where(ok, pos + step * h, pos)
    return pos + step


def _prominences(x: NDArray, peaks: NDArray) -> NDArray:
    """Each peak's height above the higher of its two bases: the lowest samples between it and
    the nearest higher sample (or the end) on either side."""
    if peaks.size == 0:
        return np.zeros(0)
    maxs, mins = _tables(x, np.maximum), _tables(x, np.minimum)
    left = _range_min(mins, _stops(maxs, peaks, -1) + 1, peaks + 1)
    right = _range_min(mins, peaks, _stops(maxs, peaks, 1))
    return x[peaks] - np.maximum(left, right)


def find_peaks(
    x: ArrayLike, *, prominence: float | None = None, distance: float | None = None
) -> tuple[NDArray, dict]:
    """Indices of the peaks of ``x`` with at least ``prominence`` and ``distance`` samples
    apart: :func:`scipy.signal.find_peaks` with only these two conditions, the same peaks.

    Parameters
    ----------
    x : array_like, shape (n,)
        The series (finite; a NaN ends a peak's base, as in scipy).
    prominence : float, optional
        Least prominence of a peak, in the units of ``x``.
    distance : float, optional
        Least spacing of two peaks, samples (at least 1): the higher peak is kept.

    Returns
    -------
    peaks : ndarray of intp, shape (k,)
        Their indices, increasing.
    properties : dict
        ``{"prominences": ndarray (k,)}`` when ``prominence`` was given, else empty.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 1:
        raise ValueError(f"x must be 1-D; got shape {x.shape}")
    if distance is not None and distance < 1:
        raise ValueError(f"distance must be at least 1 sample; got {distance}")
    peaks = _local_maxima(x)
    if distance is not None:
        peaks = peaks[_by_distance(peaks, x[peaks], distance)]
    properties: dict = {}
    if prominence is not None:
        prom = _prominences(x, peaks)
        keep = prominence <= prom
        peaks = peaks[keep]
        properties["prominences"] = prom[keep]
    return peaks, properties
