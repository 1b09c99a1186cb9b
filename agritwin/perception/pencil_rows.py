"""Each lattice row refitted through its own pixels (robust, pulled to its lattice line), and the support of a
row (share of height bands where it has plants)."""

from __future__ import annotations

import numpy as np
from numba import njit

from agritwin.perception.small_kernels import power_of, solve_in_place


@njit(cache=True, nogil=True)
def own_rows(x, u, model, ks, u_fit, band_frac, degree, n_iter, min_pixels, prior_weight, depth_power, tukey):
    """Each lattice row refitted through its own pixels (within band_frac of the spacing of its lattice line):
    x(u) = r0 + r1·u (+ r2·u²), pulled towards the lattice line by prior_weight × its pixel count at a few
    heights (so a row seen at one height keeps the lattice's direction), the band shrinking to 2.5 RMS.
    Returns n_rows × 3 coefficients (lowest power first); rows with too few pixels keep the lattice line."""
    n_rows = len(ks)
    out = np.zeros((n_rows, 3))
    n_c = degree + 1
    for row in range(n_rows):
        k = float(ks[row])
        lat = np.array([model[0] + k * model[1], model[2] + k * model[3], model[4]])
        coef = lat.copy()
        band = band_frac
        for it in range(n_iter):
            ata = np.zeros((n_c, n_c))
            atb = np.zeros(n_c)
            cnt = 0
            sq = 0.0
            for i in range(len(x)):
                ui = u[i]
                if ui > u_fit:
                    continue
                sp = model[1] + ui * model[3]
                if sp <= 1.0:
                    continue
                pred = coef[0] + coef[1] * ui + coef[2] * ui * ui
                res = (x[i] - pred) / sp
                if abs(res) > band:
                    continue
                cnt += 1
                sq += res * res
                # Far pixels are fewer (a plant shrinks with distance) and steer the direction more: weight
                # (bottom spacing / spacing here)^depth_power gives every ground distance its share.
                wi = power_of(model[1] / sp, depth_power)
                if tukey:
                    # Tukey's biweight in the band: a leaf at the band's edge pulls less than one on the row.
                    t = 1.0 - (res / band) ** 2
                    wi *= t * t
                p = wi
                for j in range(n_c):
                    q = 1.0
                    for m in range(n_c):
                        ata[j, m] += p * q
                        q *= ui
                    atb[j] += p * x[i]
                    p *= ui
            if cnt < min_pixels:
                break
            # The lattice line as pseudo-observations at three heights, weight prior_weight·cnt in all.
            w = prior_weight * cnt / 3.0
            for t in range(3):
                ut = u_fit * t / 2.0
                xt = lat[0] + lat[1] * ut + lat[2] * ut * ut
                p = 1.0
                for j in range(n_c):
                    q = 1.0
                    for m in range(n_c):
                        ata[j, m] += w * p * q
                        q *= ut
                    atb[j] += w * p * xt
                    p *= ut
            solve_in_place(ata, atb)
            for j in range(3):
                coef[j] = atb[j] if j < n_c else 0.0
            band = min(band, max(2.5 * np.sqrt(sq / cnt), 0.05))
        out[row] = coef
    return out


@njit(cache=True, nogil=True)
def row_support(x, u, model, k, band_frac, u_region, n_bands):
    """Share of the region's height bands in which row k has mask pixels within band_frac of the spacing."""
    hit = np.zeros(n_bands)
    for i in range(len(x)):
        ui = u[i]
        if ui > u_region:
            continue
        sp = model[1] + ui * model[3]
        if sp <= 0:
            continue
        xk = model[0] + k * model[1] + ui * (model[2] + k * model[3]) + model[4] * ui * ui
        if abs(x[i] - xk) <= band_frac * sp:
            hit[min(n_bands - 1, int(ui / max(1.0, u_region) * n_bands))] = 1.0
    return hit.sum() / n_bands
