"""Clumps of a column-density map (thesis §4.4.3, Fig. 4.5): the apparent clumps of the
inclined (i = 70, PA = 20), beam-convolved (FWHM 0.15 pc) CND, whose sizes the thesis gives as
~0.3-0.5 pc.

The thesis circles the clumps by eye; here a clump is a local maximum of the map (over a
footprint of one beam FWHM, or 3 pixels without a beam) at least `contrast` times the median of
the map's non-empty pixels, and its extent is the connected region around the peak above half the
peak's value (the half-maximum contour, as observers size a clump). Its size is the diameter of
the circle of that area, 2 sqrt(A/pi): for a Gaussian clump of FWHM w seen with a beam b it is
sqrt(w^2 + b^2). Peaks that fall in the half-maximum region of a brighter one are part of it.
Clumps whose peak is within `rmin_pc` of the map's centre are left out (the thesis leaves out the
inner edge's, where the outflow piles gas up).
"""

import numpy as np


def find_clumps(n_col, extent, contrast=2.0, beam_pc=None, rmin_pc=0.0):
    """List of clumps (dicts: x_pc, y_pc of the peak, peak_cm3_pc, size_pc, area_pc2,
    pixels) of a map n_col[row, column] spanning extent = (x0, x1, y0, y1) pc, brightest first."""
    from scipy import ndimage
    ny, nx = n_col.shape
    px, py = (extent[1] - extent[0]) / nx, (extent[3] - extent[2]) / ny
    positive = n_col[n_col > 0]
    if positive.size == 0:
        return []
    floor = contrast * float(np.median(positive))
    foot = max(3, int(round(beam_pc / px)) | 1) if beam_pc else 3
    peaks = np.argwhere((n_col == ndimage.maximum_filter(n_col, size=foot, mode="constant")) & (n_col >= floor))
    peaks = sorted(peaks.tolist(), key=lambda ij: -n_col[ij[0], ij[1]])
    taken = np.zeros(n_col.shape, dtype=bool)
    clumps = []
    for i, j in peaks:
        if taken[i, j]:
            continue
        peak = n_col[i, j]
        labels, _ = ndimage.label(n_col >= 0.5 * peak)
        region = labels == labels[i, j]
        taken |= region
        x, y = extent[0] + (j + 0.5) * px, extent[2] + (i + 0.5) * py
        if np.hypot(x, y) < rmin_pc:
            continue
        area = float(region.sum()) * px * py
        clumps.append({"x_pc": x, "y_pc": y, "peak_cm3_pc": float(peak), "size_pc": 2.0 * np.sqrt(area / np.pi),
                       "area_pc2": area, "pixels": int(region.sum())})
    return clumps
