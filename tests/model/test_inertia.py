"""The default inertia model (thin arcs, triangular plate) against numerical quadrature."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agile_wrist.config.robot import inertia_problem
from agile_wrist.model.inertia import Body, circular_arc, combine, triangular_plate


def _tensor_about_origin(points, weights):
    """sum w (|p|^2 I - p p^T) over quadrature points."""
    sq = np.einsum("ni,ni->n", points, points)
    return np.einsum("n,n->", weights, sq) * np.eye(3) - np.einsum(
        "n,ni,nj->ij", weights, points, points
    )


@pytest.mark.parametrize("angle_deg", [30.0, 90.0, 100.0, 150.0])
def test_arc_matches_gauss_legendre_quadrature(angle_deg):
    mass, radius = 0.14, 0.074
    phi = math.radians(angle_deg)
    start = np.array([0.0, 0.0, 1.0])
    end = np.array([-math.sin(phi), 0.0, math.cos(phi)])
    body = circular_arc(mass, radius, start, end)
    x, w = np.polynomial.legendre.leggauss(40)
    s = 0.5 * phi * (x + 1)
    pts = radius * (np.cos(s)[:, None] * start + np.sin(s)[:, None] * np.array([-1.0, 0, 0]))
    wts = mass * 0.5 * w
    com = (wts[:, None] * pts).sum(axis=0) / mass
    assert np.abs(body.com - com).max() < 1e-14 * radius
    assert (
        np.abs(body.inertia_about_origin() - _tensor_about_origin(pts, wts)).max()
        < 1e-14 * mass * radius**2
    )
    assert inertia_problem(body.inertia) is None


def test_plate_matches_subdivided_quadrature():
    rng = np.random.default_rng(3)
    v = rng.normal(size=(3, 3)) * 0.05
    body = triangular_plate(0.7, v)
    # 4^5 sub-triangles, each with the 3-point edge-midpoint rule (exact for quadratics).
    tris = [v]
    for _ in range(5):
        new = []
        for a, b, c in tris:
            ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
            new += [np.array(t) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))]
        tris = new
    pts = np.concatenate([[(t[0] + t[1]) / 2, (t[1] + t[2]) / 2, (t[2] + t[0]) / 2] for t in tris])
    wts = np.full(len(pts), 0.7 / len(pts))
    assert np.abs(body.com - v.mean(axis=0)).max() < 1e-17
    assert np.abs(body.inertia_about_origin() - _tensor_about_origin(pts, wts)).max() < 1e-17


def test_parallel_axis_and_combine():
    a = Body(0.3, np.array([0.01, 0.02, 0.03]), np.diag([1e-4, 2e-4, 2.5e-4]))
    b = Body(0.2, np.array([-0.02, 0.0, 0.05]), np.diag([3e-5, 3e-5, 4e-5]))
    both = combine([a, b])
    assert math.isclose(both.mass, 0.5)
    assert np.allclose(
        both.inertia_about_origin(),
        a.inertia_about_origin() + b.inertia_about_origin(),
        atol=1e-18,
        rtol=0,
    )
    assert np.allclose(both.com, (0.3 * a.com + 0.2 * b.com) / 0.5, atol=1e-18, rtol=0)


@pytest.mark.parametrize(
    "tensor, word",
    [
        ([[1, 0.5, 0], [0, 1, 0], [0, 0, 1]], "symmetric"),
        ([[-1, 0, 0], [0, 1, 0], [0, 0, 1]], "positive semi-definite"),
        ([[1, 0, 0], [0, 1, 0], [0, 0, 3]], "triangle inequality"),
    ],
)
def test_unphysical_inertia_is_named(tensor, word):
    assert word in inertia_problem(np.array(tensor, float))
