"""Power-basis polynomials evaluated in JAX, for every layer that carries mode shapes."""

from __future__ import annotations

from collections.abc import Sequence

import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike


def polyval(coefficients: Sequence[float] | np.ndarray, x: ArrayLike) -> Array:
    """``sum_k c_k x^k`` (ascending coefficients) by Horner's rule, traceable in ``x``."""
    x = jnp.asarray(x, dtype=float)
    out = jnp.zeros_like(x)
    for c in reversed(tuple(coefficients)):
        out = out * x + float(c)
    return out
