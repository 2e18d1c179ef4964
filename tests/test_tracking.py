"""Mode tracking by eigenvector correlation.

References: SciPy's ``linear_sum_assignment`` (the Hungarian algorithm) for
the assignment; for tracking, a family of 12-mode systems whose true mode
shapes are known at every point while two branches cross in frequency.
"""

from __future__ import annotations

import jax
import numpy as np
import pytest
import scipy.optimize
import scipy.stats

from jaxflutter.solve.tracking import best_assignment, modal_assurance, track_modes

from .conftest import slow_except


@pytest.mark.parametrize("n", slow_except({2, 3, 12}, [2, 3, 4, 7, 12]))
def test_assignment_matches_scipy_hungarian(n):
    """On MAC-like scores (a permutation plus noise) the total equals SciPy's optimum."""
    rng = np.random.default_rng(n)
    for trial in range(20):
        truth = rng.permutation(n)
        score = 0.6 * rng.random((n, n))
        score[np.arange(n), truth] += 0.4 + 0.3 * rng.random(n)
        if trial % 2:  # a near tie between two rows (two nearly coalescing modes)
            i, j = rng.choice(n, 2, replace=False)
            score[i, truth[j]] = score[i, truth[i]] - 1e-3
        rows, cols = scipy.optimize.linear_sum_assignment(score, maximize=True)
        ours = np.asarray(best_assignment(score))
        assert sorted(ours) == list(range(n))
        np.testing.assert_allclose(
            score[np.arange(n), ours].sum(), score[rows, cols].sum(), rtol=1e-12
        )


def test_modal_assurance_of_a_basis_with_itself_is_the_identity():
    q = scipy.stats.ortho_group.rvs(6, random_state=1)
    np.testing.assert_allclose(modal_assurance(q * (1 + 2j), q), np.eye(6), atol=1e-12)


def _crossing_family(n_points: int = 400):
    """Eigenvectors of ``K(t) = Q(t) diag(w(t)^2) Q(t)^T`` sorted by frequency, and the truth.

    Twelve modes; modes 3 and 4 cross in frequency at t = 0.5 (and 8, 9 at t = 0.3),
    while the basis rotates slowly (modes 0 and 1 by 0.3 rad over the sweep).
    """
    n = 12
    base = scipy.stats.ortho_group.rvs(n, random_state=7)
    t = np.linspace(0.0, 1.0, n_points)
    sorted_vectors, true_vectors = [], []
    for ti in t:
        frequencies = 1.0 + np.arange(n, dtype=float)
        frequencies[3], frequencies[4] = 4.0 + 0.5 * (ti - 0.5), 4.0 - 0.5 * (ti - 0.5)
        frequencies[8], frequencies[9] = 9.0 + 0.8 * (ti - 0.3), 9.0 - 0.8 * (ti - 0.3)
        angle = 0.3 * ti
        rotation = np.eye(n)
        rotation[:2, :2] = [[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]]
        q = base @ rotation
        stiffness = q @ np.diag(frequencies**2) @ q.T
        _, vectors = np.linalg.eigh(stiffness)  # ascending frequency: labels swap at crossings
        sorted_vectors.append(vectors)
        true_vectors.append(q)
    return np.array(sorted_vectors), np.array(true_vectors)


def test_tracking_follows_twelve_modes_through_two_frequency_crossings():
    vectors, truth = _crossing_family()
    first = np.asarray(best_assignment(np.asarray(modal_assurance(truth[0], vectors[0]))))
    orders = np.asarray(jax.jit(track_modes)(vectors.astype(complex), first))
    for p in range(vectors.shape[0]):
        mac = np.asarray(modal_assurance(truth[p], vectors[p][:, orders[p]]))
        np.testing.assert_allclose(np.diag(mac), 1.0, atol=1e-6)
    # Sorting by frequency would have swapped the crossing pairs: the tracking did not.
    assert orders[0][3] != orders[-1][3] and orders[0][8] != orders[-1][8]
