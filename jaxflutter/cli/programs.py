"""The command line's programs kept between runs, traced once (``jax.export``).

A command's own compute takes milliseconds; starting it took seconds, most of
them tracing the certified solver in Python again in every new process. JAX's
persistent compilation cache keeps the compiled code but not the trace. Here a
command's whole computation is one function of flat arrays, exported once per
input signature (shapes, dtypes, static settings) and stored beside the
compilation cache; later runs load the StableHLO and call it, so neither
tracing nor (with the cache) compiling is repeated.

The key holds the jaxflutter sources' digest and the JAX version, so an edited
or upgraded library never runs a stale program. With the cache switched off
(``JAXFLUTTER_CACHE_DIR=off``) the function is simply jitted.
"""

from __future__ import annotations

import functools
import hashlib
from collections.abc import Callable, Sequence
from pathlib import Path

import jax
import numpy as np

from .._files import write_atomically


@functools.cache
def _source_digest() -> str:
    """A digest of every module of the installed jaxflutter package."""
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _signature(name: str, leaves: Sequence, static: object) -> str:
    digest = hashlib.sha256()
    parts = [name, _source_digest(), jax.__version__, jax.default_backend(), repr(static)]
    parts += [f"{x.shape}:{x.dtype}" for x in leaves]
    digest.update("\n".join(parts).encode())
    return digest.hexdigest()[:32]


def stored_call(
    name: str, function: Callable[..., tuple], leaves: Sequence, static: object = ()
) -> tuple:
    """``function(*leaves)`` (a tuple of arrays) through the program stored for its signature.

    Args:
        name: the program's name (a file name prefix).
        function: a pure function of the array ``leaves`` returning a tuple of arrays;
            everything else it depends on must be in ``static``.
        leaves: the array arguments (NumPy or JAX arrays, or Python numbers).
        static: hashable settings ``function`` closes over (part of the key).
    """
    leaves = [np.asarray(x) for x in leaves]
    key = f"{name}-{_signature(name, leaves, static)}"
    if key not in _LOADED:
        _LOADED[key] = _load(key, function, leaves)
    return tuple(_LOADED[key](*leaves))


#: programs of this process by key: a second call with the same signature reuses one.
_LOADED: dict[str, Callable] = {}


def _load(key: str, function: Callable, leaves: Sequence[np.ndarray]) -> Callable:
    from . import compilation_cache_dir

    folder = compilation_cache_dir()
    if folder is None or not jax.config.jax_compilation_cache_dir:
        return jax.jit(function)
    path = Path(folder) / "programs" / f"{key}.bin"
    try:
        exported = jax.export.deserialize(bytearray(path.read_bytes()))
    except (OSError, ValueError):
        specs = [jax.ShapeDtypeStruct(x.shape, x.dtype) for x in leaves]
        exported = jax.export.export(jax.jit(function))(*specs)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            write_atomically(path, lambda f: f.write(exported.serialize()))
        except OSError:  # a read-only cache: run, just without storing
            pass
    return jax.jit(exported.call)
