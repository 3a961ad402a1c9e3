"""The cubic spline of Gadget-2 (thesis eq. 2.3, support h) integrated along the line of sight,
and the SPH kernel-weighted projection of particles onto an image.

W(r, h) = 8/(pi h^3) * {1 - 6u^2 + 6u^3 (u < 1/2); 2(1-u)^3 (u < 1); 0}, u = r/h.
Its line-of-sight integral is F(R, h) = f(R/h) / h^2 with f(q) = int w(sqrt(q^2 + s^2)) ds,
tabulated once (f integrates to 1 over the unit disk).
"""

import numpy as np

_TABLE_SIZE = 2049


def cubic_spline(u):
    """Gadget-2's cubic spline for h = 1 (thesis eq. 2.3)."""
    u = np.asarray(u, dtype=float)
    w = np.where(u < 0.5, 1.0 - 6.0 * u ** 2 + 6.0 * u ** 3, 2.0 * np.clip(1.0 - u, 0.0, None) ** 3)
    return 8.0 / np.pi * np.where(u < 1.0, w, 0.0)


def _projected_table():
    q = np.linspace(0.0, 1.0, _TABLE_SIZE)
    # Gauss-Legendre in s on [0, sqrt(1 - q^2)], split where u crosses 1/2 (the spline's
    # break), 64 nodes per piece.
    t, wt = np.polynomial.legendre.leggauss(64)
    t, wt = 0.5 * (t + 1.0), 0.5 * wt
    smax = np.sqrt(np.clip(1.0 - q ** 2, 0.0, None))
    f = np.zeros_like(q)
    inner = q < 0.5
    sb = np.sqrt(np.clip(0.25 - q ** 2, 0.0, None))
    for lo, hi in ((np.zeros_like(q), np.where(inner, sb, 0.0)), (np.where(inner, sb, 0.0), smax)):
        s = lo[:, None] + (hi - lo)[:, None] * t[None, :]
        u = np.sqrt(q[:, None] ** 2 + s ** 2)
        f += 2.0 * (hi - lo) * (cubic_spline(u) * wt[None, :]).sum(axis=1)
    return q, f


Q_TABLE, F_TABLE = _projected_table()


def projected_kernel(q):
    """f(q) = h^2 * int W(sqrt(R^2 + z^2), h) dz at q = R/h (zero for q >= 1)."""
    q = np.asarray(q, dtype=float)
    return np.where(q < 1.0, np.interp(q, Q_TABLE, F_TABLE), 0.0)


def project(X, Y, h, weight, extent, npix, chunk=4_000_000):
    """Kernel-weighted projection: image[j, i] = sum_p weight_p F(|R_ij - R_p|, h_p), the
    column of `weight` per unit area at pixel centres (j indexes Y, i indexes X).

    extent = (xmin, xmax, ymin, ymax); npix = (nx, ny). Smoothing lengths below one pixel are
    raised to one pixel (a particle then still spreads over its neighbouring pixels), and each
    particle whose support lies wholly inside the image is renormalised so that it deposits
    exactly its weight: the image conserves mass whatever the resolution. A particle whose
    support is wider than the image (gas thrown far out has h of hundreds of pc) is summed over
    the image's pixels alone, not over its whole footprint.
    """
    xmin, xmax, ymin, ymax = extent
    nx, ny = npix
    dx, dy = (xmax - xmin) / nx, (ymax - ymin) / ny
    pix = max(dx, dy)
    image = np.zeros(ny * nx)
    X, Y, weight = np.asarray(X, float), np.asarray(Y, float), np.asarray(weight, float)
    h = np.maximum(np.asarray(h, float), pix)
    keep = (X + h > xmin) & (X - h < xmax) & (Y + h > ymin) & (Y - h < ymax) & (weight != 0)
    X, Y, h, weight = X[keep], Y[keep], h[keep], weight[keep]
    # pixel index of each particle's centre, and its support radius in pixels
    ci = np.floor((X - xmin) / dx).astype(np.int64)
    cj = np.floor((Y - ymin) / dy).astype(np.int64)
    reach = np.ceil(h / min(dx, dy)).astype(np.int64) + 1
    wide = reach > max(nx, ny)          # a footprint over twice the image: never wholly inside
    for p in np.nonzero(wide)[0]:       # so not renormalised
        i0, i1 = max(ci[p] - reach[p], 0), min(ci[p] + reach[p] + 1, nx)
        j0, j1 = max(cj[p] - reach[p], 0), min(cj[p] + reach[p] + 1, ny)
        ii, jj = np.meshgrid(np.arange(i0, i1), np.arange(j0, j1))
        q = np.hypot(xmin + (ii + 0.5) * dx - X[p], ymin + (jj + 0.5) * dy - Y[p]) / h[p]
        image.reshape(ny, nx)[j0:j1, i0:i1] += weight[p] * projected_kernel(q) / h[p] ** 2
    for k in np.unique(reach[~wide]):
        sel = np.nonzero((reach == k) & ~wide)[0]
        off = np.arange(-k, k + 1)
        oi, oj = np.meshgrid(off, off)
        oi, oj = oi.ravel(), oj.ravel()
        step = max(1, chunk // len(oi))
        for a in range(0, len(sel), step):
            p = sel[a:a + step]
            ii = ci[p, None] + oi[None, :]
            jj = cj[p, None] + oj[None, :]
            xc = xmin + (ii + 0.5) * dx
            yc = ymin + (jj + 0.5) * dy
            q = np.hypot(xc - X[p, None], yc - Y[p, None]) / h[p, None]
            w = projected_kernel(q) / h[p, None] ** 2
            inside = (ii >= 0) & (ii < nx) & (jj >= 0) & (jj < ny)
            # renormalise particles wholly inside the image: sum w dx dy = 1
            wholly = ((X[p] - h[p] >= xmin) & (X[p] + h[p] <= xmax)
                      & (Y[p] - h[p] >= ymin) & (Y[p] + h[p] <= ymax))
            total = w.sum(axis=1) * dx * dy
            scale = np.where(wholly & (total > 0), 1.0 / np.where(total > 0, total, 1.0), 1.0)
            w *= (weight[p] * scale)[:, None]
            m = inside & (w != 0)
            image += np.bincount((jj[m] * nx + ii[m]), weights=w[m], minlength=nx * ny)
    return image.reshape(ny, nx)
