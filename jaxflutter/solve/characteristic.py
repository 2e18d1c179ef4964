"""Characteristic polynomial of the state matrix and the Routh-Hurwitz stability test.

In ``sigma = s / U`` the lag poles ``-b_j U`` of the state matrix become
``-b_j``, independent of the speed ``U``, and ``det(s I - A(U))`` becomes a
polynomial ``chi(sigma, U)`` of degree ``m`` in ``sigma`` and ``2 n`` in ``U``
whose coefficients are computed once per section. Its roots are
``lambda / U``, so for ``U > 0`` it is stable exactly when ``A(U)`` is.
Deciding stability at a speed then costs a polynomial evaluation and one Routh
array (a few hundred flops, no ``eig``): this is what makes the bracketing of
the flutter solve cheap, and it is made of elementwise operations that
vectorise on any device.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Bool, Complex, Float

from .statespace import StateMatrixCoefficients


def _poly_mul(p: dict, q: dict) -> dict:
    """Product of bivariate polynomials stored as ``{(sigma power, U power): value}``."""
    out: dict = {}
    for (i, j), a in p.items():
        for (k, l), b in q.items():
            key = (i + k, j + l)
            out[key] = out[key] + a * b if key in out else a * b
    return out


def _poly_add(p: dict, q: dict, sign: float = 1.0) -> dict:
    out = dict(p)
    for key, b in q.items():
        out[key] = out[key] + sign * b if key in out else sign * b
    return out


def _poly_neg(p: dict) -> dict:
    return {key: -v for key, v in p.items()}


def _poly_dense(p: dict, shape: tuple[int, int], zero: Array) -> Array:
    return jnp.stack(
        [jnp.stack([p.get((i, j), zero) for j in range(shape[1])]) for i in range(shape[0])]
    )


def _lag_product(poles: Array, indices) -> Array:
    """Ascending coefficients of ``prod_{j in indices} (sigma + b_j)``."""
    out = [jnp.ones((), poles.dtype)]
    for j in indices:
        b = poles[j]
        out = [b * out[0]] + [out[k - 1] + b * out[k] for k in range(1, len(out))] + [out[-1]]
    return jnp.stack(out)


def _toeplitz(kernel: Array, n_in: int) -> Array:
    """``T[t, s] = kernel[t - s]``: convolution with ``kernel`` as a matrix."""
    n_k = kernel.shape[-1]
    lag = np.arange(n_k + n_in - 1)[:, None] - np.arange(n_in)[None, :]
    valid = (lag >= 0) & (lag < n_k)
    return jnp.where(valid, kernel[np.clip(lag, 0, n_k - 1)], 0.0)


def characteristic_polynomial(
    coefficients: StateMatrixCoefficients, n_dof: int, poles: ArrayLike
) -> Float[Array, "m1 q"]:
    """Coefficients ``C[k, p]`` of ``chi(sigma, U) = sum C[k, p] sigma^k U^p`` (one section).

    ``chi(lambda / U, U) = 0`` exactly at the eigenvalues ``lambda`` of ``A(U)``;
    ``chi`` is ``U^(2 n - m) det(U sigma I - A(U))``, monic in ``sigma`` up to the
    factor ``U^(2 n)``. Shape ``(m + 1, 2 n + 1)``, ``m = 2 n + n_lag``.

    It uses the block structure of :func:`~jaxflutter.solve.statespace.state_matrix_coefficients`:
    eliminating the lag states (each driven by the same downwash ``w``) leaves
    ``det(P(s) - r(s) w(s)^T)`` with the quadratic matrix polynomial ``P`` of the
    structure and a rank-one circulatory term, which the matrix determinant lemma
    turns into ``det P - w^T adj(P) r``. The determinant and adjugate are
    expanded symbolically for ``n_dof <= 3`` (everything fuses into elementwise
    code), by all minors of a size at once up to 8 dofs
    (:func:`_determinant_and_cofactors`) and by memoised Laplace expansion of dense
    polynomial arrays beyond.

    Args:
        coefficients: ``A(U) = A0 + U A1 + U^2 A2`` of one section.
        n_dof: number of active dofs (static).
        poles: the lag poles ``b_j`` (``lags.poles``).
    """
    a0, a1, a2 = coefficients
    n = n_dof
    m = a0.shape[-1]
    n_lag = m - 2 * n
    v = slice(n, 2 * n)
    one = jnp.ones((), a0.dtype)
    zero = jnp.zeros((), a0.dtype)

    # P(sigma U) = U^2 sigma^2 I - U sigma F_v(U) - F_q(U), entries as {(sigma, U): value}.
    def entry(i: int, k: int) -> dict:
        p = {
            (1, 1): -a0[v, v][i, k],
            (1, 2): -a1[v, v][i, k],
            (0, 0): -a0[v, :n][i, k],
            (0, 2): -a2[v, :n][i, k],
        }
        if i == k:
            p[(2, 2)] = one
        return p

    p = [[entry(i, k) for k in range(n)] for i in range(n)]
    if n == 1:
        det, adj = p[0][0], [[{(0, 0): one}]]
    elif n == 2:
        det = _poly_add(_poly_mul(p[0][0], p[1][1]), _poly_mul(p[0][1], p[1][0]), -1.0)
        adj = [[p[1][1], _poly_neg(p[0][1])], [_poly_neg(p[1][0]), p[0][0]]]
    elif n == 3:

        def cofactor(r: int, c: int) -> dict:
            (i, j), (x, y) = [t for t in range(3) if t != r], [t for t in range(3) if t != c]
            minor = _poly_add(_poly_mul(p[i][x], p[j][y]), _poly_mul(p[i][y], p[j][x]), -1.0)
            return minor if (r + c) % 2 == 0 else _poly_neg(minor)

        cof = [[cofactor(r, c) for c in range(3)] for r in range(3)]
        det = _poly_add(
            _poly_add(_poly_mul(p[0][0], cof[0][0]), _poly_mul(p[0][1], cof[0][1])),
            _poly_mul(p[0][2], cof[0][2]),
        )
        adj = [[cof[k][i] for k in range(3)] for i in range(3)]
    elif n > _MAX_MINOR_DOF:
        return _characteristic_polynomial_dense(a0, a1, a2, n, jnp.asarray(poles, a0.dtype))
    side, inner = 2 * n + 1, 2 * n - 1
    if n <= 3:
        det_dense = _poly_dense(det, (side, side), zero)
        adj_dense = jnp.stack(
            [
                jnp.stack([_poly_dense(adj[i][k], (inner, inner), zero) for k in range(n)], -1)
                for i in range(n)
            ],
            -2,
        )  # (sigma, U, i, k)
    else:
        by_power = {
            (0, 0): -a0[v, :n],
            (0, 2): -a2[v, :n],
            (1, 1): -a0[v, v],
            (1, 2): -a1[v, v],
            (2, 2): jnp.eye(n, dtype=a0.dtype),
        }
        det_by_power, cofactors = _determinant_and_cofactors(by_power, n)
        det_dense = _poly_dense(det_by_power, (side, side), zero)
        adj_dense = jnp.stack(
            [
                jnp.stack(
                    [cofactors.get((i, j), jnp.zeros((n, n), a0.dtype)).T for j in range(inner)]
                )
                for i in range(inner)
            ]
        )  # (sigma, U, i, k), adj = cofactors^T
    poles = jnp.asarray(poles, dtype=a0.dtype)
    # chi = ell(sigma) det P - U^2 (sigma d + e)^T adj(P) sum_j vx_j ell_j(sigma),
    # ell = prod (sigma + b_j), ell_j = ell / (sigma + b_j), vx_j the lag columns of A2.
    chi = _toeplitz(_lag_product(poles, range(n_lag)), side) @ det_dense
    if n_lag:
        d, e = a0[2 * n, v], a1[2 * n, :n]
        pad = jnp.zeros((1, inner, n), a0.dtype)
        w_adj = jnp.concatenate([jnp.einsum("i,suik->suk", e, adj_dense), pad]) + jnp.concatenate(
            [pad, jnp.einsum("i,suik->suk", d, adj_dense)]
        )  # (sigma, U, k): (sigma d + e)^T adj
        ell_j = jnp.stack(
            [_lag_product(poles, [i for i in range(n_lag) if i != j]) for j in range(n_lag)]
        )
        rho = a2[v, 2 * n :] @ ell_j  # (k, sigma)
        outer = jnp.einsum("suk,kc->suc", w_adj, rho)
        n_s = outer.shape[0]
        diagonal = np.zeros((n_s, n_lag, n_s + n_lag - 1))
        for s_ in range(n_s):
            diagonal[s_, np.arange(n_lag), s_ + np.arange(n_lag)] = 1.0
        q = jnp.einsum("suc,sct->tu", outer, diagonal)
        chi = chi - jnp.pad(q, ((0, m + 1 - q.shape[0]), (2, side - 2 - q.shape[1])))
    return chi


# Up to this many dofs the determinant and cofactors of P come from
# _determinant_and_cofactors: per section under vmap 7 against 47 us at 4 dofs and
# 0.9 against 2.0 ms at 8, in less memory; beyond, its C(n, n/2)^2 minors outgrow it.
_MAX_MINOR_DOF = 8


def _determinant_and_cofactors(
    entries: dict[tuple[int, int], Array], n: int
) -> tuple[dict[tuple[int, int], Array], dict[tuple[int, int], Array]]:
    """Determinant and cofactor matrix of an ``n x n`` matrix of bivariate polynomials.

    ``entries[(i, j)]`` is the ``(n, n)`` matrix of the ``sigma^i U^j`` coefficients.
    Every minor of a size is expanded along its first row at once, its sub-minors and
    entries gathered by static index: the work is elementwise over minors (and over a
    ``vmap`` batch), and the traced program grows with the number of polynomial terms
    rather than the number of minors. Returns ``{(i, j): scalar}`` for ``det`` and
    ``{(i, j): (n, n)}`` for the cofactors ``C[r, c] = (-1)^(r+c) M[r, c]``.
    """
    full = tuple(range(n))
    # The minors each size needs, top-down: (rows, columns) -> position in its level.
    needed: list[dict[tuple[tuple[int, ...], tuple[int, ...]], int]] = [{} for _ in range(n + 1)]
    needed[n][(full, full)] = 0
    for r in range(n):
        for c in range(n):
            rows, cols = full[:r] + full[r + 1 :], full[:c] + full[c + 1 :]
            needed[n - 1].setdefault((rows, cols), len(needed[n - 1]))
    for size in range(n, 1, -1):
        for rows, cols in needed[size]:
            for t in range(size):
                sub_minor = (rows[1:], cols[:t] + cols[t + 1 :])
                needed[size - 1].setdefault(sub_minor, len(needed[size - 1]))
    flat = {power: value.reshape(-1) for power, value in entries.items()}
    cofactors: dict[tuple[int, int], Array] = {}
    level = {
        power: value[np.array([rows[0] * n + cols[0] for rows, cols in needed[1]])]
        for power, value in flat.items()
    }
    for size in range(2, n + 1):
        minors = list(needed[size])
        entry_index = np.array([[rows[0] * n + c for c in cols] for rows, cols in minors])
        sub_index = np.array(
            [
                [needed[size - 1][(rows[1:], cols[:t] + cols[t + 1 :])] for t in range(size)]
                for rows, cols in minors
            ]
        )
        sign = np.where(np.arange(size) % 2 == 0, 1.0, -1.0)
        subs = {power: sub[sub_index] for power, sub in level.items()}
        terms: dict[tuple[int, int], Array] = {}
        for (i, j), entry in flat.items():
            gathered = entry[entry_index] * sign
            for (k, l), sub in subs.items():
                product = gathered * sub
                key = (i + k, j + l)
                terms[key] = terms[key] + product if key in terms else product
        level = {power: term.sum(-1) for power, term in terms.items()}
        if size == n - 1:
            order = np.array(
                [
                    needed[n - 1][(full[:r] + full[r + 1 :], full[:c] + full[c + 1 :])]
                    for r in range(n)
                    for c in range(n)
                ]
            )
            checker = np.where(np.add.outer(full, full) % 2 == 0, 1.0, -1.0)
            cofactors = {p: value[order].reshape(n, n) * checker for p, value in level.items()}
    det = {power: value[0] for power, value in level.items()}
    return det, cofactors


def _poly_product(a: Array, b: Array) -> Array:
    """Product of bivariate polynomials as dense ``[sigma power, U power]`` arrays."""
    (a1, a2), (b1, b2) = a.shape, b.shape
    sigma = np.zeros((a1, b1, a1 + b1 - 1))
    speed = np.zeros((a2, b2, a2 + b2 - 1))
    for i in range(a1):
        sigma[i, np.arange(b1), i + np.arange(b1)] = 1.0
    for j in range(a2):
        speed[j, np.arange(b2), j + np.arange(b2)] = 1.0
    return jnp.einsum("ij,kl,ikp,jlq->pq", a, b, sigma, speed)


def _poly_sum(terms: list[Array]) -> Array:
    rows = max(t.shape[0] for t in terms)
    cols = max(t.shape[1] for t in terms)
    return sum(jnp.pad(t, ((0, rows - t.shape[0]), (0, cols - t.shape[1]))) for t in terms)  # type: ignore[return-value]


def _characteristic_polynomial_dense(
    a0: Array, a1: Array, a2: Array, n: int, poles: Array
) -> Array:
    """:func:`characteristic_polynomial` for any ``n_dof``, by memoised Laplace expansion.

    ``chi = ell det P + det [[P, rho], [w^T, 0]]`` (the bordered determinant is
    ``-w^T adj(P) rho``, so every term of its expansion carries exactly one
    downwash factor ``w = sigma d + e`` and one lag factor
    ``rho = U^2 sum_j vx_j ell_j``: the rank-one structure holds exactly, with
    no cancelling terms). Minors over leading rows are memoised by their
    column set, ``2^(n+1)`` of them; each polynomial product is one dense
    contraction.
    """
    m = a0.shape[-1]
    n_lag = m - 2 * n
    v = slice(n, 2 * n)
    entries = []
    for i in range(n):
        row = []
        for k in range(n):
            p = jnp.zeros((3, 3), a0.dtype)
            p = p.at[0, 0].set(-a0[v, :n][i, k]).at[0, 2].set(-a2[v, :n][i, k])
            p = p.at[1, 1].set(-a0[v, v][i, k]).at[1, 2].set(-a1[v, v][i, k])
            row.append(p.at[2, 2].set(1.0 if i == k else 0.0))
        entries.append(row)
    ell = _lag_product(poles, range(n_lag))[:, None]
    if n_lag:
        ell_j = jnp.stack(
            [_lag_product(poles, [i for i in range(n_lag) if i != j]) for j in range(n_lag)]
        )
        rho = a2[v, 2 * n :] @ ell_j  # (i, sigma power)
        for i in range(n):
            entries[i].append(jnp.zeros((n_lag, 3), a0.dtype).at[:, 2].set(rho[i]))
        d, e = a0[2 * n, v], a1[2 * n, :n]
        entries.append([jnp.stack([e[k], d[k]])[:, None] for k in range(n)])
    size = n + 1 if n_lag else n
    minors: dict[tuple[int, ...], Array] = {(): jnp.ones((1, 1), a0.dtype)}

    def minor(columns: tuple[int, ...]) -> Array:
        """Determinant of the leading ``len(columns)`` rows on ``columns`` (ascending)."""
        if columns not in minors:
            r = len(columns) - 1
            terms = []
            for t, c in enumerate(columns):
                if r == n and c == n:  # the bordered matrix's zero corner
                    continue
                term = _poly_product(entries[r][c], minor(columns[:t] + columns[t + 1 :]))
                terms.append(term if (r + t) % 2 == 0 else -term)
            minors[columns] = _poly_sum(terms)
        return minors[columns]

    chi = _poly_product(ell, minor(tuple(range(n))))
    if n_lag:
        chi = _poly_sum([chi, minor(tuple(range(size)))])
    return _poly_sum([chi, jnp.zeros((m + 1, 2 * n + 1), a0.dtype)])[: m + 1, : 2 * n + 1]


def coefficients_at(chi: Float[Array, "m1 q"], speed: ArrayLike) -> list[Array]:
    """``[c_0(U), ..., c_m(U)]``, coefficients of ``chi(., U)`` in ``sigma``, any speed shape."""
    speed = jnp.asarray(speed)
    # Horner's rule, one row at a time: elementwise work that XLA fuses (a
    # contraction with the powers of U becomes tiny batched matmuls under vmap).
    out = []
    for k in range(chi.shape[0]):
        value = chi[k, -1] * jnp.ones_like(speed)
        for p in range(chi.shape[1] - 2, -1, -1):
            value = value * speed + chi[k, p]
        out.append(value)
    return out


def _shifted(chi: Array, speed: ArrayLike, tol: float) -> list[Array]:
    """Coefficients of ``chi(sigma + tol / U, U)`` in ``sigma``, to first order in the shift."""
    c = coefficients_at(chi, speed)
    h = tol / jnp.asarray(speed)
    return [c[k] + (k + 1) * h * c[k + 1] for k in range(len(c) - 1)] + [c[-1]]


def _shifted_rows(chi: Array, speed: ArrayLike, tol: float) -> Array:
    """:func:`_shifted` as one array of shape ``(m + 1,)`` plus the shape of ``speed``."""
    speed = jnp.asarray(speed)
    rows = chi.reshape(chi.shape + (1,) * speed.ndim)
    value = rows[:, -1] * jnp.ones_like(speed)
    for p in range(chi.shape[1] - 2, -1, -1):
        value = value * speed + rows[:, p]
    h = tol / speed
    weights = np.arange(1, chi.shape[0]).reshape((-1,) + (1,) * speed.ndim)
    return value.at[:-1].add(weights * h * value[1:])


def _first_column(chi: Array, speed: ArrayLike, tol: float, rolled: bool) -> list[Array]:
    """Routh first column of ``chi(., U)`` shifted to ``Re = tol``, one entry per row.

    Written out entry by entry (``rolled=False``), the array's ~``m^2 / 4``
    divisions and differences fuse into straight-line code: fastest to run on
    batches. That code is also dozens of kernels per call site, and compiling
    them dominates a single solve's start-up; ``rolled=True`` keeps the rows
    as arrays and loops over them (``lax.scan``, a few kernels): the same
    arithmetic in the same order, compiled in about half the time, run a few
    times slower in batches.
    """
    if rolled:
        return _routh_column_rolled(_shifted_rows(chi, speed, tol))
    return _routh_column(_shifted(chi, speed, tol))


def _routh_column(c: list[Array]) -> list[Array]:
    """First column of the Routh array of ``sum c_k s^k`` (leading coefficient scaled to 1)."""
    m = len(c) - 1
    descending = [ck / c[m] for ck in c[::-1]]
    previous, current = descending[0::2], descending[1::2]
    first_column = [previous[0], current[0]]
    for _ in range(m - 1):
        ratio = previous[0] / current[0]
        row = [
            previous[j + 1] - ratio * (current[j + 1] if j + 1 < len(current) else 0.0)
            for j in range(len(previous) - 1)
        ]
        first_column.append(row[0])
        previous, current = current, row
    return first_column


def _routh_column_rolled(c: Array) -> list[Array]:
    """:func:`_routh_column` of ascending coefficients ``c`` of shape ``(m + 1, ...)``, in a loop.

    The rows are padded with zeros to one length, so a row's missing last
    entry enters as ``0`` exactly as in the written-out array.
    """
    m = c.shape[0] - 1
    descending = c[::-1] / c[m]
    previous, current = descending[0::2], descending[1::2]
    if current.shape[0] < previous.shape[0]:
        current = jnp.concatenate([current, jnp.zeros_like(previous[:1])])

    def next_row(rows, _):
        previous, current = rows
        ratio = previous[0] / current[0]
        row = jnp.concatenate([previous[1:] - ratio * current[1:], jnp.zeros_like(previous[:1])])
        return (current, row), row[0]

    _, rest = jax.lax.scan(next_row, (previous, current), length=m - 1)
    return [previous[0], current[0], *rest]


def routh_stable(
    chi: Float[Array, "m1 q"], speed: ArrayLike, tol: float, rolled: bool = False
) -> Bool[Array, ...]:
    """Routh-Hurwitz test: every eigenvalue of ``A(U)`` has ``Re lambda < tol``.

    Args:
        chi: :func:`characteristic_polynomial` of one section.
        speed: speeds ``U > 0`` of any shape.
        tol: growth-rate threshold (``1 / time`` in units of ``1 / omega_alpha``).
        rolled: evaluate the Routh array's rows in a loop (static): the same arithmetic,
            compiled in about half the time and run a few times slower on batches;
            for single solves, where compiling dominates.

    The polynomial is shifted by ``sigma -> sigma + tol / U`` to first order
    (the square of the shift is below round-off for the speeds and tolerances
    the solver uses). ``A(U)`` is stable iff every entry of the first column
    of the Routh array is positive; NaN compares False, so non-finite input is
    never stable. Returns a boolean array of the shape of ``speed``.
    """
    first_column = _first_column(chi, speed, tol, rolled)
    stable = first_column[1] > 0
    for entry in first_column[2:]:
        stable = stable & (entry > 0)
    return stable


def hurwitz_determinant(
    chi: Float[Array, "m1 q"], speed: ArrayLike, tol: float
) -> Float[Array, ...]:
    """Next-to-last Hurwitz determinant ``Delta_{m-1}`` of ``chi(., U)`` shifted to ``Re = tol``.

    For the monic shifted polynomial, Orlando's formula gives
    ``Delta_{m-1} = (-1)^(m(m-1)/2) prod_{i<j} (sigma_i + sigma_j)`` over its
    roots; it is positive on the stable side and vanishes exactly where a
    complex pair reaches the line. It is the product of the Routh
    first-column entries ``r_1 ... r_{m-1}``. Shape of ``speed``.
    """
    return _hurwitz_product(_first_column(chi, speed, tol, False))


def _hurwitz_product(column: list[Array]) -> Array:
    """``Delta_{m-1} = r_1 ... r_{m-1}`` from the Routh first ``column`` ``r_0 ... r_m``."""
    out = jnp.ones_like(column[0])
    for entry in column[1:-1]:
        out = out * entry
    return out


def _log_margin(column: list[Array], speed: Array, exponent: int) -> Array:
    """``sum log |r_k| (k = 1 .. m-1) + exponent log U``, one logarithm per four entries."""
    m = len(column) - 1
    entries = [jnp.abs(entry) for entry in column[1:m]]
    margin = exponent * jnp.log(speed)
    # Grouped products cannot overflow: each entry is within about 1e+-80 for
    # speeds in 1e-9 .. 1e9.
    for start in range(0, len(entries), 4):
        group = entries[start]
        for entry in entries[start + 1 : start + 4]:
            group = group * entry
        margin = margin + jnp.log(group)
    return margin


def hurwitz_screen(
    chi: Float[Array, "m1 q"],
    speed: ArrayLike,
    tol: float,
    n_lag: int,
    slope: bool = False,
    rolled: bool = False,
) -> tuple[Array, ...]:
    """Routh-Hurwitz stability at ``speed`` and the Hurwitz margin ``h(U)``.

    ``h(U) = log |Delta_{m-1}(U)| + e log U`` with
    ``e = m (m-1) / 2 - n_lag (n_lag - 1) / 2``: the pair sums of
    :func:`hurwitz_determinant` scale as ``1 / U`` in ``sigma = s / U``
    except those between two lag roots (``-b_j``), so ``h`` is
    ``log |prod (lambda_i + lambda_j)|`` less the lag-lag pairs: smooth, with
    a sharp dip where a lightly damped pair comes close to the line, and
    ``-inf`` where it crosses. A hump of instability between two stable
    speeds therefore lies in a dip of ``h``, which the flutter solve looks
    for.

    Returns ``(stable, h)`` of the shape of ``speed``, and with ``slope=True``
    also ``dh/dU``, exact, by forward-mode differentiation through the Routh
    array (the tangents ride in the same fused kernels as the values: cheaper
    than a second array for a difference quotient, and exact where one would
    lose digits to cancellation). ``rolled`` as for :func:`routh_stable`.
    """
    speed = jnp.asarray(speed, dtype=float)
    m = chi.shape[0] - 1
    exponent = m * (m - 1) // 2 - n_lag * (n_lag - 1) // 2

    def screen(u: Array) -> tuple[Array, Array]:
        column = _first_column(chi, u, tol, rolled)
        stable = column[1] > 0
        for entry in column[2:]:
            stable = stable & (entry > 0)
        return _log_margin(column, u, exponent), stable

    if not slope:
        margin, stable = screen(speed)
        return stable, margin
    margin, d_margin, stable = jax.jvp(screen, (speed,), (jnp.ones_like(speed),), has_aux=True)
    return stable, margin, d_margin


def crossing_eigenvalue_estimate(
    chi: Float[Array, "m1 q"],
    speed: ArrayLike,
    tol: float,
    allow_real: ArrayLike = True,
    allow_pair: ArrayLike = True,
) -> Complex[Array, ""]:
    """The eigenvalue of ``A(U)`` on the line ``Re lambda = tol``, at a speed next to a crossing.

    With ``p`` the polynomial shifted to that line, ``p(i y) = R(y^2) + i y
    Q(y^2)`` with real polynomials ``R`` and ``Q``, and a root on the line
    makes ``y^2`` a common root of both. The candidates are ``y = 0`` (a real
    root crossing) and the square roots of the real positive roots of ``Q``
    (eigenvalues of its companion matrix, of size about ``m / 2``; within
    ``1e-3`` of the real axis); the one a
    Newton correction ``|p / p'|`` puts nearest a root of ``p`` wins. (The
    Routh array's auxiliary polynomial would give the pair directly, but slow
    lag roots near the origin make its last rows round-off.) ``allow_real``
    and ``allow_pair`` (booleans) keep only the real or only the pair
    candidates, where the bracket says which kind crossed
    (:func:`crossing_kinds`): a slow real lag root next to the origin can
    otherwise look nearer than a crossing pair. Returns
    ``tol + i U y`` for one speed (a scalar), accurate to first order in the
    distance from the crossing: the start of the confirmation.
    """
    c = jnp.stack(_shifted(chi, speed, tol))
    m = c.shape[0] - 1
    even = c[0::2] * (-1.0) ** np.arange(m // 2 + 1)
    odd = c[1::2] * (-1.0) ** np.arange((m + 1) // 2)
    z = _polynomial_roots(odd if odd.shape[0] > 1 else even)
    # A pair close to the line makes Q nearly share a double root there, which
    # the companion eig splits into a complex pair of relative size ~sqrt(eps):
    # near-real roots count, by their real part.
    real_positive = (jnp.abs(jnp.imag(z)) <= 1e-3 * jnp.abs(z)) & (jnp.real(z) > 0)
    sigma = jnp.concatenate(
        [jnp.zeros(1, complex), 1j * jnp.sqrt(jnp.where(real_positive, jnp.real(z), 0.0))]
    )
    # Horner's rule for p and p' (complex powers cost logarithms and exponentials).
    p, dp = c[m] * jnp.ones_like(sigma), jnp.zeros_like(sigma)
    for k in range(m - 1, -1, -1):
        dp = dp * sigma + p
        p = p * sigma + c[k]
    distance = jnp.abs(p / jnp.where(dp != 0, dp, 1.0))
    allowed = jnp.concatenate(
        [jnp.asarray(allow_real)[None], real_positive & jnp.asarray(allow_pair)]
    )
    distance = jnp.where(allowed, distance, jnp.inf)
    return tol + jnp.asarray(speed) * sigma[jnp.argmin(distance)]


def crossing_kinds(
    chi: Float[Array, "m1 q"], lo: ArrayLike, hi: ArrayLike, tol: float, rolled: bool = False
) -> tuple[Array, Array]:
    """``(allow_real, allow_pair)``: which kind of root crossed ``Re = tol`` in ``[lo, hi]``.

    A real root crosses where ``chi(tol / U, U)`` (the shifted constant
    coefficient) changes sign, a pair where the Hurwitz determinant
    ``Delta_{m-1}`` does (Orlando). Where exactly one of them changes sign,
    only that kind is allowed; otherwise (both, or neither: a bracket too
    coarse to tell) both are. ``rolled`` as for :func:`routh_stable`.
    """
    ends = jnp.stack([jnp.asarray(lo), jnp.asarray(hi)])
    constant = _shifted(chi, ends, tol)[0] > 0
    hurwitz = _hurwitz_product(_first_column(chi, ends, tol, rolled)) > 0
    real, pair = constant[0] != constant[1], hurwitz[0] != hurwitz[1]
    return real | ~pair, pair | ~real


def _polynomial_roots(coefficients: Array) -> Complex[Array, " d"]:
    """Roots of the polynomial with ascending ``coefficients`` (its companion's eigenvalues)."""
    degree = coefficients.shape[0] - 1
    companion = jnp.zeros((degree, degree), coefficients.dtype)
    companion = companion.at[1:, :-1].set(jnp.eye(degree - 1, dtype=coefficients.dtype))
    companion = companion.at[:, -1].set(-coefficients[:-1] / coefficients[-1])
    return jnp.linalg.eigvals(companion).astype(complex)
