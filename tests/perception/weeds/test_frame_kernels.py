"""The numba loops of the whole-frame features give what the plain numpy/OpenCV definitions give."""

from __future__ import annotations

import cv2
import numpy as np

from agritwin.perception.weeds.continuity import STEPS, ANGLES_DEG
from agritwin.perception.weeds.filters import kernel_px, scale_kernels, sum_kernels
from agritwin.perception.weeds.frame_kernels import edge_continuity, enclosed, label_sparse, vegetation_sums


def _blobs(rng, h=48, w=64):
    mask = (cv2.GaussianBlur(rng.random((h, w)).astype(np.float32), (0, 0), 2.0) > 0.52).astype(np.uint8)
    rgb = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    return rgb, mask, n, labels, stats


def _reference_continuity(edges, lab_near, n, max_steps):
    """The former numpy version: shifted ANDs of the whole edge image, summed per label with np.bincount."""
    h, w = edges.shape
    k = max_steps
    padded = np.zeros((h + 2 * k, w + 2 * k), bool)
    padded[k:k + h, k:k + w] = edges
    ys, xs = np.nonzero(edges)
    lab = lab_near[ys, xs].astype(np.int64)
    count = np.bincount(lab, minlength=n)[:n].astype(float)
    sums = np.zeros((4, n))
    for i, a in enumerate(ANGLES_DEG):
        dy, dx = STEPS[a]
        run, steps = edges.copy(), np.zeros(edges.shape, int)
        for j in range(1, k + 1):
            run &= padded[k + j * dy:k + j * dy + h, k + j * dx:k + j * dx + w]
            steps += run
        sums[i] = np.bincount(lab, weights=steps[ys, xs], minlength=n)[:n]
    return count, sums


def test_edges_and_continuity_equal_the_shifted_and_definition():
    rng = np.random.default_rng(3)
    for scale in ("a", "b", "c"):
        rgb, mask, n, labels, stats = _blobs(rng)
        grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY) * mask
        horizontal, vertical = scale_kernels(scale)
        gx = cv2.filter2D(grey.astype(np.float32), cv2.CV_32F, horizontal, borderType=cv2.BORDER_REPLICATE)
        gy = cv2.filter2D(grey.astype(np.float32), cv2.CV_32F, vertical, borderType=cv2.BORDER_REPLICATE)
        lab_near = cv2.dilate(labels.astype(np.uint16), np.ones((3, 3), np.uint8))
        threshold = 24.0 if scale != "b" else 24.5  # b's 1/3 is not exact in float32: stay off the ties
        edges = (np.maximum(np.abs(gx), np.abs(gy)) > threshold) & (lab_near > 0)
        want_count, want_sums = _reference_continuity(edges, lab_near, n, 8)
        n_px = kernel_px(scale)
        want = np.ones(n, bool)
        want[0] = False
        count, sums = edge_continuity(cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY), mask, labels, want, n_px,
                                      int(np.floor(threshold * n_px)), 8)
        assert np.array_equal(count[1:], want_count[1:]) and np.array_equal(sums[:, 1:], want_sums[:, 1:])
        assert count[1:].sum() > 50  # the frames have edges to compare


def test_kernel_sums_in_the_pass_equal_filter2d_at_every_scale():
    """The running sums inside edge_continuity against cv2.filter2D's integer sums (BORDER_REPLICATE, centred
    anchor) of the masked grey, thresholded alike: the same edges, so the same counts, at scales a–e."""
    rng = np.random.default_rng(4)
    for scale in ("a", "b", "c", "d", "e"):
        rgb, mask, n, labels, stats = _blobs(rng, h=37, w=53)
        grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
        h_int, v_int, n_px = sum_kernels(scale)
        sx = cv2.filter2D(grey * mask, cv2.CV_16S, h_int, borderType=cv2.BORDER_REPLICATE).astype(int)
        sy = cv2.filter2D(grey * mask, cv2.CV_16S, v_int, borderType=cv2.BORDER_REPLICATE).astype(int)
        lab_near = cv2.dilate(labels.astype(np.uint16), np.ones((3, 3), np.uint8))
        threshold_sum = 24 * n_px
        edges = ((np.abs(sx) > threshold_sum) | (np.abs(sy) > threshold_sum)) & (lab_near > 0)
        want_count, want_sums = _reference_continuity(edges, lab_near, n, 8)
        want = np.ones(n, bool)
        want[0] = False
        count, sums = edge_continuity(grey, mask, labels, want, n_px, threshold_sum, 8)
        assert np.array_equal(count[1:], want_count[1:]) and np.array_equal(sums[:, 1:], want_sums[:, 1:])
        assert count[1:].sum() > 50


def test_sparse_labels_equal_opencv_numbering():
    rng = np.random.default_rng(5)
    for _ in range(40):
        h, w = rng.integers(5, 50, 2)
        img = (rng.random((h, w)) < rng.uniform(0.02, 0.5)).astype(np.uint8)
        _, labels, stats, _ = cv2.connectedComponentsWithStats(img, connectivity=8)
        mine, area = label_sparse(img)
        assert np.array_equal(mine, labels) and np.array_equal(area[1:], stats[1:, cv2.CC_STAT_AREA])


def test_blob_sums_equal_numpy_moments():
    rng = np.random.default_rng(9)
    _, mask, n, labels, stats = _blobs(rng)
    dist = cv2.distanceTransform(np.pad(mask, 1), cv2.DIST_L2, 3)
    opened = np.stack([mask, cv2.erode(mask, np.ones((3, 3), np.uint8))])
    area = np.maximum(stats[:, cv2.CC_STAT_AREA].astype(float), 1.0)
    want = np.ones(n, bool)
    want[0] = False
    dsum, mom, kept, hull2 = vegetation_sums(labels, want, dist, opened, stats, area)
    for lab in range(1, n):
        ys, xs = np.nonzero(labels == lab)
        dx, dy = xs - xs.mean(), ys - ys.mean()
        assert np.allclose(mom[:, lab], [np.sum(dx * dx), np.sum(dy * dy), np.sum(dx * dy)], rtol=1e-9, atol=1e-9)
        assert np.isclose(dsum[lab], dist[1:-1, 1:-1][ys, xs].sum())
        assert kept[1, lab] == opened[1][ys, xs].sum()
        pts = np.stack([xs, ys], axis=1).astype(np.int32)
        assert hull2[lab] / 2.0 == cv2.contourArea(cv2.convexHull(pts))  # exact: integer corners


def test_hull_areas_equal_opencv_on_thin_and_touching_shapes():
    """Lines, single rows and columns, L shapes and blobs at the image border: the rows' end pixels hold the
    hull, so its area is OpenCV's exactly."""
    rng = np.random.default_rng(11)
    for _ in range(30):
        h, w = rng.integers(3, 30, 2)
        img = (rng.random((h, w)) < rng.uniform(0.05, 0.9)).astype(np.uint8)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(img, connectivity=8)
        want = np.ones(n, bool)
        want[0] = False
        area = np.maximum(stats[:, cv2.CC_STAT_AREA].astype(float), 1.0)
        *_, hull2 = vegetation_sums(labels, want, np.zeros((h + 2, w + 2), np.float32),
                                    np.zeros((0, h, w), np.uint8), stats, area)
        for lab in range(1, n):
            ys, xs = np.nonzero(labels == lab)
            pts = np.stack([xs, ys], axis=1).astype(np.int32)
            assert hull2[lab] / 2.0 == cv2.contourArea(cv2.convexHull(pts))


def test_solidity_from_row_ends_equals_the_contour_definition_with_nested_blobs():
    """A blob in another's hole has no outer contour (the former definition left its solidity at 1); the rays
    test finds it, and every other blob's solidity is its contour's hull ratio."""
    from agritwin.perception.weeds.frame_features import FrameFeatureParams, _solidity, frame_features

    rng = np.random.default_rng(12)
    rgb, mask, _, _, _ = _blobs(rng, h=60, w=80)
    mask[5:35, 5:35] = 0
    cv2.rectangle(mask, (6, 6), (33, 33), 1, 2)  # a ring
    mask[15:25, 14:22] = 1  # a blob in its hole
    mask[12:14, 14:16] = 1  # and a small one
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    want = np.ones(n, bool)
    want[0] = False
    inner = labels[20, 18]
    assert enclosed(labels, want, np.arange(n), stats)[inner]
    params = FrameFeatureParams()
    solidity = frame_features(rgb, mask, labels, stats, params=params)[:, 4 + 3]
    expected = _solidity(mask, labels, stats[:, cv2.CC_STAT_AREA].astype(float))
    assert expected[inner] == 1.0 and np.allclose(solidity[1:], expected[1:], rtol=0, atol=1e-12)


def test_bbdt_labelling_equals_the_default():
    """detect_weeds labels with CCL_BBDT (faster stats): the same labels, stats and centroids as the default."""
    rng = np.random.default_rng(13)
    for _ in range(40):
        h, w = rng.integers(2, 120, 2)
        img = (cv2.GaussianBlur(rng.random((h, w)).astype(np.float32), (0, 0), rng.uniform(0.3, 3.0))
               > rng.uniform(0.3, 0.7)).astype(np.uint8)
        ref = cv2.connectedComponentsWithStats(img, connectivity=8)
        out = cv2.connectedComponentsWithStatsWithAlgorithm(img, 8, cv2.CV_32S, cv2.CCL_BBDT)
        assert ref[0] == out[0] and all(np.array_equal(a, b, equal_nan=True) for a, b in zip(ref[1:], out[1:]))
