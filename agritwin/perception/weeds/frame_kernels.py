"""The per-pixel loops of detect_weeds compiled with numba: edges and continuity in one pass, the per-blob sums
in one pass, and the splitting's thin pixels collected in one pass and labelled by a union–find over them alone.

Before, each per-blob sum was an `np.bincount` over the gathered vegetation pixels and continuity eight shifted
ANDs of the whole frame per angle: a dozen full-frame passes and temporaries. Here only the blobs asked for are
summed, and the results are the same numbers: the edge test is exact in integers (the kernels' sums of grey-level
differences), the continuity counts are integers, and the moments agree to about 1e−13.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# (row step, column step) per angle, in continuity.ANGLES_DEG order (0°, 45°, 90°, 135°; rows grow downwards).
ANGLE_STEPS = np.array([[0, 1], [-1, 1], [-1, 0], [-1, -1]], dtype=np.int64)


@njit(cache=True, nogil=True)
def edge_continuity(grey: np.ndarray, mask: np.ndarray, labels: np.ndarray, want: np.ndarray, n_px: int,
                    threshold_sum: int, max_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """The paper's kernels of n_px (scale a..e: 2..6) on the masked greyscale, the edges and their continuity in
    one pass. grey: H×W uint8 (soil is zeroed here, where mask is 0). The kernels' sums of differences are those of
    cv2.filter2D with filters.sum_kernels(scale) and BORDER_REPLICATE (anchor at the kernel's centre):
    gx = Σ over the n rows y − n//2 … of (g[·, x − 1] − g[·, x]), gy = Σ over the n columns x − n//2 … of
    (g[y − 1, ·] − g[y, ·]), from a running column sum and a running row sum. An edge is a pixel where either
    exceeds threshold_sum and that lies on or next to vegetation; it belongs to the largest label in its 3×3
    neighbourhood (what cv2.dilate of the label image gives). Returns per label the edge-pixel count and, per
    angle, the summed steps its edge pixels continue (4 × n), for the wanted labels.

    Every run looks right (0°) or into the row above (45°, 90°, 135°). Visiting the rows top to bottom and each
    row right to left, the run length (capped at max_steps) of the next pixel along each angle is known already:
    a pixel's own run is one more than it, so each pixel costs four lookups instead of four walks."""
    h, w = labels.shape
    n = len(want)
    count = np.zeros(n)
    sums = np.zeros((4, n))
    lo = n_px // 2  # the kernels' anchor: n_px rows (columns) from lo before the pixel
    hi = n_px - 1 - lo
    # The loops below are written to vectorise: per row, whole-row passes without branches, then a walk over
    # the row's edge pixels only.
    g = np.empty((h, w), np.int32)  # the masked grey
    for y in range(h):
        for x in range(w):
            g[y, x] = np.int32(grey[y, x]) * np.int32(mask[y, x])
    col = np.zeros(w, np.int32)  # Σ of g over the rows y − lo … y + hi (clamped), per column
    for j in range(-lo, hi + 1):
        jj = min(max(j, 0), h - 1)
        for x in range(w):
            col[x] += g[jj, x]
    rows = np.zeros((2, w), np.int32)  # Σ of g over the columns x − lo … x + hi (clamped), this row and above
    padded = np.empty(w + n_px - 1, np.int32)  # one row of g, replicated lo left and hi right
    edge = np.zeros(w, np.bool_)
    near = np.zeros(w + 2, np.int32)  # the largest label of the 3 rows around y, per column (index x + 1)
    # Run lengths of edges per angle, this row and the row above (index y & 1), per column x + 1.
    run = np.zeros((2, 4, w + 2), np.int32)
    for y in range(h):
        now, above = y & 1, (y + 1) & 1
        if y > 0:
            out_row, in_row = max(y - 1 - lo, 0), min(y + hi, h - 1)
            for x in range(w):
                col[x] += g[in_row, x] - g[out_row, x]
        for k in range(lo):
            padded[k] = g[y, 0]
        for x in range(w):
            padded[lo + x] = g[y, x]
        for k in range(hi):
            padded[lo + w + k] = g[y, w - 1]
        acc = np.int32(0)
        for k in range(n_px - 1):
            acc += padded[k]
        for x in range(w):
            acc += padded[x + n_px - 1]
            rows[now, x] = acc
            acc -= padded[x]
        up = above if y > 0 else now  # the row above the first is itself (BORDER_REPLICATE): no gy there
        edge[0] = abs(rows[up, 0] - rows[now, 0]) > threshold_sum
        for x in range(1, w):
            edge[x] = (abs(col[x - 1] - col[x]) > threshold_sum) | (abs(rows[up, x] - rows[now, x]) > threshold_sum)
        y0, y1 = max(y - 1, 0), min(y + 1, h - 1)
        for x in range(w):
            la, lb, lc = labels[y0, x], labels[y, x], labels[y1, x]
            la = la if la > lb else lb
            near[x + 1] = la if la > lc else lc
        for a in range(4):
            for c in range(w + 2):
                run[now, a, c] = 0
        for x in range(w - 1, -1, -1):
            if not edge[x]:
                continue
            lab = max(max(near[x], near[x + 1]), near[x + 2])
            if lab == 0:
                continue
            c = x + 1
            r0 = run[now, 0, c + 1]
            r45 = run[above, 1, c + 1] if y > 0 else 0
            r90 = run[above, 2, c] if y > 0 else 0
            r135 = run[above, 3, c - 1] if y > 0 else 0
            run[now, 0, c] = min(r0 + 1, max_steps)
            run[now, 1, c] = min(r45 + 1, max_steps)
            run[now, 2, c] = min(r90 + 1, max_steps)
            run[now, 3, c] = min(r135 + 1, max_steps)
            if not want[lab]:
                continue
            count[lab] += 1.0
            sums[0, lab] += r0
            sums[1, lab] += r45
            sums[2, lab] += r90
            sums[3, lab] += r135
    return count, sums


@njit(cache=True, nogil=True)
def vegetation_sums(labels: np.ndarray, want: np.ndarray, dist: np.ndarray, opened: np.ndarray,
                    stats: np.ndarray, safe_area: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per wanted label, in one pass over its pixels: Σ distance to soil (dist has one pixel of border), the
    second central moments (xx, yy, xy; 3 × n, around the label's mean = Σ / safe_area), per opening radius the
    pixels that survive it (R × n), and twice the area of the convex hull of its pixel centres (from each row's
    leftmost and rightmost pixel, which hold every hull vertex; an integer, so exact). The moments are summed
    around each label's box corner (stats' x, y), so the raw sums stay small and subtracting the mean loses
    nothing that matters (about 1e−13 of the value); they are integers, summed in closed form per run of a label
    along a row (Σu and Σu² of consecutive columns), so only the distance and the openings are read per pixel."""
    h, w = labels.shape
    r = opened.shape[0]
    n = len(safe_area)
    dsum = np.zeros(n)
    # Σu, Σv, Σu², Σv², Σuv around the box corner: integers, summed exactly per run of a label along a row
    raw = np.zeros((5, n), np.int64)
    kept_px = np.zeros((r, n), np.int64)
    # Each wanted label's rows (its box height) in one buffer: the first and last column holding it.
    start = np.zeros(n + 1, np.int64)
    for lab in range(n):
        start[lab + 1] = start[lab] + (stats[lab, 3] if want[lab] else 0)
    first = np.full(start[n], w, np.int64)
    last = np.full(start[n], -1, np.int64)
    for y in range(h):
        x = 0
        while x < w:
            lab = labels[y, x]
            if lab == 0 or not want[lab]:
                x += 1
                continue
            xa = x
            d = dsum[lab]  # the same additions in the same order as one per pixel into dsum
            while x < w and labels[y, x] == lab:
                d += dist[y + 1, x + 1]
                for i in range(r):
                    kept_px[i, lab] += opened[i, y, x]
                x += 1
            dsum[lab] = d
            u0, u1, v = xa - stats[lab, 0], x - 1 - stats[lab, 0], y - stats[lab, 1]
            run_px = u1 - u0 + 1
            su = (u0 + u1) * run_px // 2
            raw[0, lab] += su
            raw[1, lab] += v * run_px
            raw[2, lab] += (u1 * (u1 + 1) * (2 * u1 + 1) - (u0 - 1) * u0 * (2 * u0 - 1)) // 6
            raw[3, lab] += v * v * run_px
            raw[4, lab] += v * su
            k = start[lab] + v
            if xa < first[k]:
                first[k] = xa
            last[k] = x - 1
    kept = kept_px.astype(np.float64)
    mom = np.zeros((3, n))
    for lab in range(n):
        a = safe_area[lab]
        mu, mv = float(raw[0, lab]) / a, float(raw[1, lab]) / a
        mom[0, lab] = float(raw[2, lab]) - a * mu * mu
        mom[1, lab] = float(raw[3, lab]) - a * mv * mv
        mom[2, lab] = float(raw[4, lab]) - a * mu * mv
    hull2 = np.zeros(n, np.int64)
    for lab in range(n):
        if want[lab]:
            hull2[lab] = _hull_area2(first[start[lab]:start[lab + 1]], last[start[lab]:start[lab + 1]])
    return dsum, mom, kept, hull2


@njit(cache=True, nogil=True)
def _hull_area2(first: np.ndarray, last: np.ndarray) -> int:
    """Twice the area of the convex hull of the points (first[i], i) and (last[i], i) of the rows i that hold any
    (first ≤ last): Andrew's monotone chain over points already sorted by (row, column), then the shoelace sum."""
    m = len(first)
    px = np.empty(2 * m, np.int64)
    py = np.empty(2 * m, np.int64)
    k = 0
    for i in range(m):
        if first[i] > last[i]:
            continue
        px[k], py[k] = first[i], i
        k += 1
        if last[i] != first[i]:
            px[k], py[k] = last[i], i
            k += 1
    if k < 3:
        return 0
    hx = np.empty(2 * k, np.int64)
    hy = np.empty(2 * k, np.int64)
    t = 0
    for rev in range(2):  # the chain one way along the sorted points, then back
        base = t
        for j in range(k):
            i = j if rev == 0 else k - 1 - j
            while t >= base + 2 and ((hx[t - 1] - hx[t - 2]) * (py[i] - hy[t - 2])
                                     - (hy[t - 1] - hy[t - 2]) * (px[i] - hx[t - 2])) <= 0:
                t -= 1
            hx[t], hy[t] = px[i], py[i]
            t += 1
        t -= 1  # the last point of each chain is the first of the other
    area2 = 0
    for j in range(t):
        jn = j + 1 if j + 1 < t else 0
        area2 += hx[j] * hy[jn] - hx[jn] * hy[j]
    return abs(area2)


@njit(cache=True, nogil=True)
def enclosed(labels: np.ndarray, cand: np.ndarray, group: np.ndarray, stats: np.ndarray) -> np.ndarray:
    """Per label, True when it is a candidate and the rays up, down, left and right from its first pixel (in
    raster order) all meet one same other blob (group[label]: the blob a label belongs to). A blob inside a hole
    of another is enclosed by it, so every ray out of it meets that blob: False proves a blob is not in a hole."""
    h, w = labels.shape
    n = len(cand)
    out = np.zeros(n, np.bool_)
    hits = np.zeros(n + 1, np.int64)
    for lab in range(1, n):
        if not cand[lab]:
            continue
        y = stats[lab, 1]
        x = stats[lab, 0]
        while labels[y, x] != lab:
            x += 1
        hits[:] = 0
        for d in range(4):
            dy, dx = (-1, 0) if d == 0 else (1, 0) if d == 1 else (0, -1) if d == 2 else (0, 1)
            yy, xx = y + dy, x + dx
            while 0 <= yy < h and 0 <= xx < w:
                other = labels[yy, xx]
                if other != 0 and other != lab:
                    hits[group[other]] |= 1 << d
                yy += dy
                xx += dx
        for q in range(n + 1):
            if hits[q] == 15 and q != group[lab]:
                out[lab] = True
                break
    return out


@njit(cache=True, nogil=True)
def thin_candidates(labels: np.ndarray, thick: np.ndarray, exg: np.ndarray, allowed: np.ndarray,
                    min_thick_px: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The splitting's pass over the frame: per label the thick pixels (count, Σ excess green), and the thin
    pixels (vegetation the opening removed) of the allowed labels holding at least min_thick_px thick pixels, as
    row and column lists in raster order. Thin pixels are few: they are collected in the same pass and the
    labels that turn out too thin are dropped from the list afterwards."""
    h, w = labels.shape
    n = len(allowed)
    thick_area = np.zeros(n, np.int64)
    thick_exg = np.zeros(n)
    ys = np.empty(h * w, np.int64)
    xs = np.empty(h * w, np.int64)
    k = 0
    for y in range(h):
        for x in range(w):
            lab = labels[y, x]
            if lab == 0:
                continue
            if thick[y, x] != 0:
                thick_area[lab] += 1
                thick_exg[lab] += exg[y, x]
            elif allowed[lab]:
                ys[k] = y
                xs[k] = x
                k += 1
    j = 0
    for i in range(k):
        if thick_area[labels[ys[i], xs[i]]] >= min_thick_px:
            ys[j] = ys[i]
            xs[j] = xs[i]
            j += 1
    return thick_area, thick_exg, ys[:j].copy(), xs[:j].copy()


@njit(cache=True, nogil=True)
def piece_sums(ys: np.ndarray, xs: np.ndarray, piece: np.ndarray, labels: np.ndarray, thick: np.ndarray,
               exg: np.ndarray, m: int, near_px: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per thin piece (piece[i] in 1..m−1 for the thin pixel ys[i], xs[i]): the blob it lies in, how many of its
    pixels lie within near_px (Chebyshev) of a thick pixel, and Σ excess green."""
    h, w = labels.shape
    parent = np.zeros(m, np.int64)
    near = np.zeros(m, np.int64)
    exg_sum = np.zeros(m)
    for i in range(len(ys)):
        y, x, q = ys[i], xs[i], piece[i]
        parent[q] = labels[y, x]
        exg_sum[q] += exg[y, x]
        hit = False
        for yy in range(max(y - near_px, 0), min(y + near_px + 1, h)):
            for xx in range(max(x - near_px, 0), min(x + near_px + 1, w)):
                if thick[yy, xx] != 0:
                    hit = True
                    break
            if hit:
                break
        if hit:
            near[q] += 1
    return parent, near, exg_sum


@njit(cache=True, nogil=True)
def _find(parent: np.ndarray, i: int) -> int:
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@njit(cache=True, nogil=True)
def label_points(ys: np.ndarray, xs: np.ndarray, h: int, w: int) -> tuple[np.ndarray, np.ndarray]:
    """8-connected labels (1 … m−1) of a few pixels of an h × w image, given in raster order, numbered as
    cv2.connectedComponentsWithStats numbers them (by the first 2×2 block, in raster order, that holds a pixel of
    the component: its block-based labelling meets them in that order). Returns each pixel's label and the pixel
    count per label (index 0 unused). A union–find over the pixels themselves, so a frame with a few dozen thin
    pixels costs a few dozen steps, not a labelling of the whole frame."""
    k = len(ys)
    index = np.full((h, w), -1, np.int32)  # int32: half the frame-sized fill of int64
    parent = np.arange(k)
    for i in range(k):
        y, x = ys[i], xs[i]
        index[y, x] = i
        for dy, dx in ((0, -1), (-1, -1), (-1, 0), (-1, 1)):
            yy, xx = y + dy, x + dx
            if 0 <= yy < h and 0 <= xx < w and index[yy, xx] >= 0:
                a, b = _find(parent, i), _find(parent, index[yy, xx])
                if a != b:
                    parent[max(a, b)] = min(a, b)
    first_block = np.full(k, np.iinfo(np.int64).max)
    blocks_per_row = (w + 1) // 2
    for i in range(k):
        r = _find(parent, i)
        first_block[r] = min(first_block[r], (ys[i] // 2) * blocks_per_row + xs[i] // 2)
    roots = np.flatnonzero(parent == np.arange(k))
    order = roots[np.argsort(first_block[roots], kind="mergesort")]
    label_of_root = np.zeros(k, np.int32)
    for j in range(len(order)):
        label_of_root[order[j]] = j + 1
    piece = np.zeros(k, np.int32)
    area = np.zeros(len(order) + 1, np.int64)
    for i in range(k):
        q = label_of_root[_find(parent, i)]
        piece[i] = q
        area[q] += 1
    return piece, area


def label_sparse(img: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """label_points of an image's non-zero pixels, as a label image (int32) and the pixel count per label."""
    ys, xs = np.nonzero(img)
    piece, area = label_points(ys.astype(np.int64), xs.astype(np.int64), img.shape[0], img.shape[1])
    out = np.zeros(img.shape, np.int32)
    out[ys, xs] = piece
    return out, area
