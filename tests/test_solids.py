"""The verifier's foot solids against the terrain (wpsynth/check/solids.py): the separating-axis
separation of two boxes against closed forms and against brute-force sampling, the blocks of a
stair profile, and a foot tipped on its toe behind a riser."""

from __future__ import annotations

import numpy as np
import pytest

from wpsynth.check.solids import box_separation
from wpsynth.model.terrain import Block, SwingProfile, profile_blocks


def _rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot(rng) -> np.ndarray:
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def _one(centre, half, R, block) -> float:
    return float(box_separation(np.asarray(centre)[None], np.asarray(half), R[None], block)[0])


def test_separation_of_aligned_boxes_is_their_gap():
    block = Block(np.array([1.0, 0.0, 0.0]), np.array([0.5, 0.5, 0.5]), np.eye(3))
    # a 0.2 m cube whose face is 0.03 m from the block's
    assert _one([0.4 - 0.03, 0.0, 0.0], [0.1] * 3, np.eye(3), block) == pytest.approx(0.03)
    # overlapping by 0.02 m along x: minus the depth
    assert _one([0.4 + 0.02, 0.0, 0.0], [0.1] * 3, np.eye(3), block) == pytest.approx(-0.02)


def test_a_foot_tipped_on_its_toe_reaches_the_riser_with_its_top():
    """A foot box (length 0.16, top 0.06 m) rolled by theta about its toe edge on the floor,
    its toe a distance d behind a riser 0.10 m high: its top front edge is at
    ``toe + h sin(theta)``, so the separation is ``d - h sin(theta)`` (closed form) until it
    touches."""
    L, h, d = 0.16, 0.06, 0.025
    riser = Block(np.array([d + 1.0, 0.0, 0.05]), np.array([1.0, 1.0, 0.05]), np.eye(3))
    for theta in (0.1, 0.3, 0.5):
        R = _rot_y(theta)  # heel up: the foot's x axis points down-forward
        toe = np.zeros(3)
        centre = toe + R @ np.array([-L / 2, 0.0, h / 2])
        gap = _one(centre, [L / 2, 0.045, h / 2], R, riser)
        assert gap == pytest.approx(d - h * np.sin(theta), abs=1e-12)


def _surface_points(centre, half, R, n=9) -> np.ndarray:
    u = np.linspace(-1.0, 1.0, n)
    a, b = np.meshgrid(u, u)
    pts = []
    for ax in range(3):
        for sgn in (-1.0, 1.0):
            p = np.zeros((a.size, 3))
            others = [i for i in range(3) if i != ax]
            p[:, ax] = sgn
            p[:, others[0]], p[:, others[1]] = a.ravel(), b.ravel()
            pts.append(p)
    return np.asarray(centre) + (np.vstack(pts) * half) @ R.T


def _inside(points, block: Block) -> np.ndarray:
    local = (points - block.centre) @ block.rotation
    return np.all(np.abs(local) <= block.half, axis=1)


def test_separation_bounds_the_sampled_distance_and_detects_overlap():
    """Random box pairs: a positive separation is a lower bound on the distance between the
    boxes' sampled surfaces, and a box pair with a sampled point of one inside the other has a
    negative one."""
    rng = np.random.default_rng(7)
    seen = {"apart": 0, "overlap": 0}
    for _ in range(200):
        block = Block(rng.normal(size=3) * 0.1, rng.uniform(0.02, 0.1, 3), _rot(rng))
        centre, half, R = rng.normal(size=3) * 0.1, rng.uniform(0.02, 0.1, 3), _rot(rng)
        sep = _one(centre, half, R, block)
        pa = _surface_points(centre, half, R)
        pb = _surface_points(block.centre, block.half, block.rotation)
        overlap = _inside(pa, block).any() or _inside(pb, Block(centre, half, R)).any()
        if overlap:
            seen["overlap"] += 1
            assert sep < 0
        elif sep > 0:
            seen["apart"] += 1
            dist = np.sqrt(((pa[:, None] - pb[None]) ** 2).sum(-1)).min()
            assert sep <= dist + 1e-12
    assert min(seen.values()) > 20


def test_a_profile_s_blocks_are_its_raised_treads_widened_by_the_tolerance():
    profile = SwingProfile((-0.105, 0.145), (-0.08, 0.0, 0.08))
    blocks = profile_blocks(profile, tolerance=0.02)
    assert len(blocks) == 2
    tops = [b.centre[2] + b.half[2] for b in blocks]
    bottoms = [b.centre[2] - b.half[2] for b in blocks]
    assert tops == pytest.approx([0.0, 0.08]) and bottoms == pytest.approx([-0.08, -0.08])
    # the stance tread from its rear edge to its front edge, 0.02 m wider on each side
    assert blocks[0].centre[0] - blocks[0].half[0] == pytest.approx(-0.125)
    assert blocks[0].centre[0] + blocks[0].half[0] == pytest.approx(0.165)
    assert blocks[1].centre[0] - blocks[1].half[0] == pytest.approx(0.125)
