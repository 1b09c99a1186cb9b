"""Procedural weed seedlings seen from above: species-like shapes drawn with numpy/OpenCV (no PyBullet).

Narrow-leaf (grasses): one to four blades from a base, long, tapered, slightly curved, from hair-thin
(black-grass, loose silky-bent) to the broad single blade of young maize or wheat seen close up. Broad-leaf: seed
leaves (a pair of ovate or strap-like cotyledons: sugar beet, fat hen), rosettes of round, ovate or lobed leaves on
petioles (charlock, shepherd's purse, cranesbill), whorls of narrow pointed leaves (cleavers) and finely divided
leaves (mayweed). Leaf colour is drawn per plant in HSV around real seedlings' range, with a midrib, shading and
pixel texture; soil is gravel or fine earth. `weed_patch` makes a labelled training patch; `weed_sprite` is the
hook for a field renderer: the plant alone, RGBA, on a transparent background.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

NARROW_FORMS = ("thin_grass", "blade", "broad_blade")
BROAD_FORMS = ("cotyledons", "strap_cotyledons", "rosette", "lobed_rosette", "whorl", "divided")
# Supersampling: shapes are drawn this many times larger and shrunk, for smooth (anti-aliased) outlines.
SUPERSAMPLE = 2
# Raggedness (spread of the half-width multiplier) of grass blades' edges.
BLADE_JITTER = (0.1, 0.3)


@dataclass(frozen=True)
class WeedModelParams:
    """patch_px: side of a training patch; plant_fill_range / narrow_fill_range: a broad / narrow plant's extent
    over the patch side (grass blades and close-ups of a single blade often run out of the picture);
    hue_range / sat_range / val_range: leaf colour in OpenCV HSV (hue 0–180); soil_kinds: backgrounds drawn."""

    patch_px: int = 150
    plant_fill_range: tuple[float, float] = (0.7, 1.1)
    narrow_fill_range: tuple[float, float] = (0.85, 1.5)
    hue_range: tuple[float, float] = (28.0, 46.0)
    sat_range: tuple[float, float] = (90.0, 210.0)
    val_range: tuple[float, float] = (80.0, 170.0)
    soil_kinds: tuple[str, ...] = ("gravel", "earth")
    soil_value_range: tuple[float, float] = (90.0, 170.0)
    soil_hue_range: tuple[float, float] = (12.0, 18.0)
    soil_sat_range: tuple[float, float] = (60.0, 130.0)
    soil_grain_grey_range: tuple[float, float] = (18.0, 40.0)
    blur_sigma_px_range: tuple[float, float] = (0.2, 0.7)
    mottle_sigma_px_range: tuple[float, float] = (1.0, 4.0)
    mottle_gain_range: tuple[float, float] = (0.02, 0.08)
    gloss_level_range: tuple[float, float] = (2.5, 4.0)
    leaf_grain_grey_range: tuple[float, float] = (1.0, 4.0)
    chroma_gain_range: tuple[float, float] = (0.15, 0.4)


def _hsv_rgb(h: float, s: float, v: float) -> np.ndarray:
    """One OpenCV HSV colour (hue 0–180) as float RGB."""
    hsv = np.array([[[np.clip(h, 0, 179), np.clip(s, 0, 255), np.clip(v, 0, 255)]]], dtype=np.uint8)
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)[0, 0].astype(float)


def _leaf_colour(rng: np.random.Generator, params: WeedModelParams) -> np.ndarray:
    hsv = np.array([[[rng.uniform(*params.hue_range), rng.uniform(*params.sat_range),
                      rng.uniform(*params.val_range)]]], dtype=np.float32)
    return cv2.cvtColor(hsv.astype(np.uint8), cv2.COLOR_HSV2RGB)[0, 0].astype(float)


def _polygon_leaf(base: np.ndarray, angle: float, length: float, width: float, *, tip_power: float,
                  serration: float, rng: np.random.Generator, samples: int = 40) -> np.ndarray:
    """Outline (N×2) of a leaf from base along angle: half-width profile width·sin(πt)^tip_power shifted
    towards the base, optional serrated edge, slight bend."""
    t = np.linspace(0.0, 1.0, samples)
    profile = np.sin(np.pi * np.clip(t, 0, 1)) ** tip_power
    if serration > 0:
        profile = profile * (1.0 + serration * np.abs(np.sin(t * np.pi * rng.integers(4, 9))))
    half = 0.5 * width * profile * _edge_jitter(samples, rng)
    bend = rng.uniform(-0.25, 0.25) * length * t ** 2
    d = np.array([math.cos(angle), math.sin(angle)])
    nrm = np.array([-d[1], d[0]])
    along = base + np.outer(t * length, d) + np.outer(bend, nrm)
    left = along + half[:, None] * nrm
    right = along - half[:, None] * nrm
    return np.concatenate([left, right[::-1]])


def _edge_jitter(n: int, rng: np.random.Generator, amplitude: tuple[float, float] = (0.03, 0.15)) -> np.ndarray:
    """Multiplier of a leaf's half-width along it: real outlines are ragged (damage, curl, the threshold),
    the photos' outlines turn less straight than smooth polygons do."""
    j = np.convolve(rng.normal(0, 1, n + 2), np.ones(3) / 3, mode="valid")
    return np.clip(1.0 + rng.uniform(*amplitude) * j, 0.4, 1.6)


def _blade(base, angle, length, width, rng) -> np.ndarray:
    """A grass blade: uniform width, tapering only near the tip, curving as it grows."""
    t = np.linspace(0.0, 1.0, 40)
    half = 0.5 * width * np.clip((1.0 - t) / 0.25, 0, 1) ** 0.7
    # Grass outlines in the photos turn as much as rosettes' (mean turning 21–27° over 4 px at 128 px, vs 15°
    # for smooth blades): torn, curled and half-shaded edges, so blades get the raggedest edges.
    half = np.maximum(half * _edge_jitter(len(t), rng, BLADE_JITTER), 0.3)
    curve = rng.uniform(-0.6, 0.6)
    ang = angle + curve * t
    steps = np.stack([np.cos(ang), np.sin(ang)], axis=1) * (length / len(t))
    along = base + np.cumsum(steps, axis=0)
    nrm = np.stack([-np.sin(ang), np.cos(ang)], axis=1)
    return np.concatenate([along + half[:, None] * nrm, (along - half[:, None] * nrm)[::-1]])


def _shapes(form: str, size: float, rng: np.random.Generator) -> list[tuple[np.ndarray, float]]:
    """(outline, shade) of each leaf of a plant centred at 0 whose extent is about size pixels."""
    c = np.zeros(2)
    a0 = rng.uniform(0, 2 * math.pi)
    out = []
    if form == "thin_grass":
        for i in range(rng.integers(1, 5)):
            base = c + rng.normal(0, size * 0.03, 2)
            out.append((_blade(base - 0.5 * size * np.array([math.cos(a0), math.sin(a0)]), a0 + rng.normal(0, 0.5),
                               size * rng.uniform(0.6, 1.0), size * rng.uniform(0.015, 0.04), rng), 1.0))
    elif form == "blade":
        # Wheat-like: the photos' wheat has ~5 outline parts and ~6 tips (blades crossing, cut by the picture's
        # edge, broken by the threshold), so two to four blades from a common base, fanning out.
        for i in range(rng.integers(2, 5)):
            ang = a0 + rng.normal(0, 0.6)
            base = -0.5 * size * np.array([math.cos(a0), math.sin(a0)]) + rng.normal(0, size * 0.04, 2)
            out.append((_blade(base, ang, size * rng.uniform(0.6, 1.1), size * rng.uniform(0.05, 0.11), rng), 1.0))
    elif form == "broad_blade":
        # Maize-like: the photos' maize blade is long for its width (width / sqrt(area) 0.35, skeleton length /
        # sqrt(area) 2.9, ~4 tips): one to three wide blades, the younger ones unrolling from the first one's sheath.
        base = -0.5 * size * np.array([math.cos(a0), math.sin(a0)])
        out.append((_blade(base, a0, size * rng.uniform(0.9, 1.2), size * rng.uniform(0.16, 0.32), rng), 1.0))
        for _ in range(int(rng.choice([0, 1, 1, 2]))):
            ang = a0 + rng.normal(0, 0.7)
            out.append((_blade(base + size * rng.uniform(0.1, 0.35) * np.array([math.cos(a0), math.sin(a0)]), ang,
                               size * rng.uniform(0.4, 0.9), size * rng.uniform(0.08, 0.22), rng), 0.9))
    elif form in ("cotyledons", "strap_cotyledons"):
        aspect = rng.uniform(1.3, 2.2) if form == "cotyledons" else rng.uniform(2.8, 4.5)
        length = size * 0.5
        for k in range(2):
            ang = a0 + k * math.pi + rng.normal(0, 0.2)
            out.append((_polygon_leaf(c, ang, length, length / aspect, tip_power=0.6, serration=0.0, rng=rng), 1.0))
        if rng.random() < 0.4:  # first true leaves between the seed leaves
            for k in range(2):
                ang = a0 + math.pi / 2 + k * math.pi
                out.append((_polygon_leaf(c, ang, length * 0.5, length * 0.35, tip_power=0.7, serration=0.0,
                                          rng=rng), 0.85))
    elif form in ("rosette", "lobed_rosette"):
        n = int(rng.integers(3, 8))
        for k in range(n):
            ang = a0 + 2 * math.pi * k / n + rng.normal(0, 0.2)
            length = size * 0.5 * rng.uniform(0.6, 1.0)
            stalk = length * rng.uniform(0.15, 0.4)
            d = np.array([math.cos(ang), math.sin(ang)])
            out.append((_polygon_leaf(c, ang, stalk + 1, max(size * 0.02, 1.5), tip_power=0.1, serration=0.0,
                                      rng=rng), 1.0))
            serr = rng.uniform(0.08, 0.22) if form == "lobed_rosette" else rng.uniform(0.0, 0.08)
            out.append((_polygon_leaf(c + d * stalk, ang, length - stalk, (length - stalk) * rng.uniform(0.7, 1.1),
                                      tip_power=0.5, serration=serr, rng=rng), rng.uniform(0.8, 1.1)))
    elif form == "whorl":
        for tier in range(int(rng.integers(1, 3))):
            n = int(rng.integers(4, 9))
            for k in range(n):
                ang = a0 + 2 * math.pi * k / n + tier * 0.3
                length = size * 0.5 * rng.uniform(0.5, 1.0) * (0.7 if tier else 1.0)
                out.append((_polygon_leaf(c, ang, length, length * rng.uniform(0.25, 0.45), tip_power=0.8,
                                          serration=0.0, rng=rng), 1.0))
    elif form == "divided":
        for k in range(int(rng.integers(3, 6))):
            ang = a0 + rng.uniform(0, 2 * math.pi)
            length = size * 0.5 * rng.uniform(0.6, 1.0)
            d = np.array([math.cos(ang), math.sin(ang)])
            out.append((_blade(c, ang, length, max(size * 0.02, 1.5), rng), 1.0))
            for j in range(int(rng.integers(2, 5))):
                p = c + d * length * rng.uniform(0.2, 0.9)
                side = ang + rng.choice([-1, 1]) * rng.uniform(0.6, 1.2)
                out.append((_blade(p, side, length * rng.uniform(0.15, 0.35), max(size * 0.018, 1.3), rng), 1.0))
    else:
        raise ValueError(f"unknown weed form {form!r}; known: {', '.join(NARROW_FORMS + BROAD_FORMS)}")
    return out


def _draw_plant(canvas: np.ndarray, alpha: np.ndarray, form: str, centre: np.ndarray, size: float,
                colour: np.ndarray, rng: np.random.Generator, params: WeedModelParams) -> None:
    """Draw the plant's leaves (supersampled coordinates) into canvas (float RGB) and alpha (0/1)."""
    h, w = alpha.shape
    leaves = np.zeros((h, w), np.uint8)
    veins = np.zeros((h, w), np.uint8)
    shapes = _shapes(form, size, rng)[:254]
    tints = np.ones((len(shapes) + 1, 3))
    for i, (outline, shade) in enumerate(shapes):
        cv2.fillPoly(leaves, [np.round((outline + centre) * 8).astype(np.int32)], i + 1, lineType=cv2.LINE_8,
                     shift=3)
        tints[i + 1] = shade * rng.uniform(0.92, 1.08, 3)
        half = len(outline) // 2
        if size > 30 and half > 2:
            mid = 0.5 * (outline[:half] + outline[::-1][:half]) + centre
            cv2.polylines(veins, [np.round(mid * 8).astype(np.int32)], False, 1,
                          thickness=max(1, int(size / 60)), shift=3)
    sel = leaves > 0
    if not sel.any():
        return
    # Light falls from one side: a smooth gradient across the plant; the midribs are a little darker.
    ys, xs = np.nonzero(sel)
    g = rng.normal(0, 1, 2)
    grad = 1.0 + 0.15 * np.tanh(((xs - centre[0]) * g[0] + (ys - centre[1]) * g[1]) / max(size, 1.0))
    grad = grad * np.where(veins[ys, xs] > 0, 0.85, 1.0)
    # Real leaves are mottled and catch the light: their excess green varies inside the leaf (the photos' spread
    # of normalised excess green is ~1.5 rendered spreads above the old flat leaves'), and glossy spots turn
    # grey, so the vegetation mask gets ragged edges and holes as a real threshold does.
    mottle = _smooth_noise((h, w), rng.uniform(*params.mottle_sigma_px_range) * SUPERSAMPLE, rng)[ys, xs]
    shade = grad * (1.0 + rng.uniform(*params.mottle_gain_range) * mottle)
    rgb = colour[None, :] * tints[leaves[ys, xs]] * shade[:, None]
    # Real leaves also vary in hue (yellower tips and stems, bluer bases): the photos' spread of Lab a/b and of
    # normalised excess green inside a plant is 1.3–2 × what brightness mottling alone gives.
    chroma = _smooth_noise((h, w), rng.uniform(*params.mottle_sigma_px_range) * 2 * SUPERSAMPLE, rng)[ys, xs]
    rgb = rgb * (1.0 + rng.uniform(*params.chroma_gain_range) * chroma[:, None] * np.array([1.0, 0.2, -1.0]))
    gloss = np.clip((mottle - rng.uniform(*params.gloss_level_range)) * 2.0, 0.0, 1.0)[:, None]
    grey = rgb.mean(axis=1, keepdims=True) * 1.25
    canvas[ys, xs] = rgb * (1 - gloss) + grey * gloss
    alpha[ys, xs] = 1.0


def _smooth_noise(shape: tuple[int, int], sigma_px: float, rng: np.random.Generator) -> np.ndarray:
    """Gaussian noise smoothed at sigma_px and scaled to unit spread (drawn at a quarter of the resolution)."""
    h, w = shape
    small = rng.normal(0, 1, (h // 4 + 2, w // 4 + 2)).astype(np.float32)
    small = cv2.GaussianBlur(small, (0, 0), max(sigma_px / 4, 0.3))
    big = cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR)
    return big / max(float(big.std()), 1e-6)


def _soil(shape: tuple[int, int], kind: str, rng: np.random.Generator, params: WeedModelParams) -> np.ndarray:
    """Gravel (pebbles of mixed grey/beige/brown) or fine brown earth, as float RGB."""
    h, w = shape
    hue = rng.uniform(*params.soil_hue_range)
    base = _hsv_rgb(hue, rng.uniform(*params.soil_sat_range), rng.uniform(*params.soil_value_range))
    img = np.ones((h, w, 3)) * base
    if kind == "gravel":
        for _ in range(int(rng.integers(40, 160)) * (h * w) // (450 * 450)):
            cx, cy = rng.uniform(0, w), rng.uniform(0, h)
            ax = rng.uniform(0.02, 0.09) * w
            # Pebbles: greys and beiges around the soil's hue, never greener (the photos' soil hue is 15 ± 1:
            # orange-brown, whose excess green is about zero, so no pebble passes the vegetation threshold).
            col = _hsv_rgb(hue + rng.uniform(-4, 2), rng.uniform(10, 90), rng.uniform(70, 220))
            cv2.ellipse(img, (int(cx), int(cy)), (int(ax), int(ax * rng.uniform(0.6, 1.0))),
                        float(rng.uniform(0, 180)), 0, 360, col.tolist(), -1)
    # Grain at a third of the resolution, enlarged: the look of earth without a full-size noise field.
    small = rng.normal(0, 1, (h // SUPERSAMPLE + 1, w // SUPERSAMPLE + 1)).astype(np.float32)
    small = cv2.GaussianBlur(small, (0, 0), rng.uniform(0.5, 1.5))
    noise = cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR)
    img += (noise / max(float(noise.std()), 1e-6) * rng.uniform(*params.soil_grain_grey_range))[..., None]
    return img


def _forms(kind: str) -> tuple[str, ...]:
    if kind == "narrow":
        return NARROW_FORMS
    if kind == "broad":
        return BROAD_FORMS
    raise ValueError(f"weed kind must be 'broad' or 'narrow', got {kind!r}")


def weed_sprite(kind: str, *, rng: np.random.Generator, size_px: int,
                params: WeedModelParams = WeedModelParams()) -> np.ndarray:
    """The field renderer's hook: one weed of `kind` seen from above, RGBA uint8 of size_px × size_px, the plant
    filling most of it, transparent around it (usable as a ground decal or billboard texture)."""
    s = size_px * SUPERSAMPLE
    canvas = np.zeros((s, s, 3))
    alpha = np.zeros((s, s))
    form = str(rng.choice(_forms(kind)))
    _draw_plant(canvas, alpha, form, np.array([s / 2, s / 2]), 0.9 * s, _leaf_colour(rng, params), rng, params)
    rgba = np.dstack([canvas, alpha * 255.0])
    rgba = cv2.resize(rgba, (size_px, size_px), interpolation=cv2.INTER_AREA)
    return np.clip(rgba, 0, 255).astype(np.uint8)


def weed_patch(kind: str, *, rng: np.random.Generator, params: WeedModelParams = WeedModelParams(),
               form: str | None = None) -> np.ndarray:
    """A labelled training patch: one weed of `kind` on soil, RGB uint8 patch_px × patch_px, as a camera above
    a seedling tray or a field sees it (blur, sensor noise). form: one of the kind's forms (None: drawn)."""
    forms = _forms(kind)
    if form is not None and form not in forms:
        raise ValueError(f"form {form!r} is not a {kind} form; known: {', '.join(forms)}")
    n = params.patch_px
    s = n * SUPERSAMPLE
    img = _soil((s, s), str(rng.choice(params.soil_kinds)), rng, params)
    canvas = np.zeros((s, s, 3))
    alpha = np.zeros((s, s))
    form = str(rng.choice(forms)) if form is None else form
    size = s * rng.uniform(*(params.narrow_fill_range if kind == "narrow" else params.plant_fill_range))
    centre = np.array([s / 2, s / 2]) + rng.uniform(-0.15, 0.15, 2) * s
    colour = _leaf_colour(rng, params)
    _draw_plant(canvas, alpha, form, centre, size, colour, rng, params)
    a = alpha[..., None]
    img = cv2.resize(img * (1 - a) + canvas * a, (n, n), interpolation=cv2.INTER_AREA)
    a_n = cv2.resize(alpha, (n, n), interpolation=cv2.INTER_AREA)[..., None]
    img += rng.normal(0, 1, img.shape) * rng.uniform(*params.leaf_grain_grey_range) * a_n  # leaf texture
    img = cv2.GaussianBlur(img, (0, 0), rng.uniform(*params.blur_sigma_px_range))
    img += rng.normal(0, rng.uniform(1, 4), img.shape)
    return np.clip(img, 0, 255).astype(np.uint8)


@dataclass(frozen=True)
class WeedMeshParams:
    """The PyBullet field's weeds as 3-D ribbons of the seedling outlines, unit radius and height (the renderer
    scales them): broad leaves lie near the ground, rising from base_height to tip_height of the plant's height;
    grass blades rise from the base to the top; no leaf is narrower than 2·min_half_width."""

    broad_base_height: float = 0.35
    broad_tip_height: float = 0.1
    narrow_base_height: float = 0.05
    narrow_tip_height: float = 1.0
    min_half_width: float = 0.05  # of the unit radius


def weed_mesh(kind: str, variant: int, *, params: WeedMeshParams = WeedMeshParams()
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices (V×3), triangles (T×3) and normals (V×3) of one weed prototype, one-sided (the caller doubles
    them): every leaf outline of a seedling form (the form by variant) as a ribbon from its base to its tip.
    Deterministic in kind and variant."""
    forms = _forms(kind)
    rng = np.random.default_rng([0x5EED, len(kind), int(variant)])
    shapes = _shapes(forms[int(variant) % len(forms)], 2.0, rng)
    lo, hi = ((params.narrow_base_height, params.narrow_tip_height) if kind == "narrow"
              else (params.broad_base_height, params.broad_tip_height))
    verts, tris = [], []
    for outline, _ in shapes:
        half = len(outline) // 2
        left, right = outline[:half] / 2.0, outline[::-1][:half] / 2.0  # plant extent 2 → unit radius
        # A camera 1 m up sees 2–3 mm a pixel: hair-thin blades get the field meshes' former blade width.
        mid, off = 0.5 * (left + right), 0.5 * (left - right)
        norm = np.linalg.norm(off, axis=1, keepdims=True)
        off = off * np.maximum(norm, params.min_half_width) / np.maximum(norm, 1e-9)
        left, right = mid + off, mid - off
        t = np.linspace(0.0, 1.0, half)
        z = lo + (hi - lo) * t
        base = sum(len(v) for v in verts)
        verts.append(np.column_stack([np.concatenate([left, right]), np.concatenate([z, z])]))
        i = np.arange(half - 1)
        tris.append(np.column_stack([base + i, base + i + 1, base + half + i]))
        tris.append(np.column_stack([base + i + 1, base + half + i + 1, base + half + i]))
    v = np.concatenate(verts)
    # Centred on the plant's position and fitted to its radius: the truth (scoring, tracker) is a disc there.
    xy = v[:, :2] - 0.5 * (v[:, :2].min(axis=0) + v[:, :2].max(axis=0))
    v[:, :2] = xy / max(float(np.linalg.norm(xy, axis=1).max()), 1e-9)
    # Seen from above: every front face winds anticlockwise, so its normal is the lit +z (the caller adds the
    # back faces with flipped normals).
    t = np.concatenate(tris).astype(np.int32)
    e1, e2 = v[t[:, 1], :2] - v[t[:, 0], :2], v[t[:, 2], :2] - v[t[:, 0], :2]
    down = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0
    t[down] = t[down][:, ::-1]
    return v, t, np.tile([0.0, 0.0, 1.0], (len(v), 1))
