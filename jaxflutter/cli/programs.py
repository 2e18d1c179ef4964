"""The command line's programs, compiled once and kept between runs as executables.

A command's own compute takes milliseconds; starting it took seconds, spent
tracing the certified solver in Python, lowering it and compiling it again in
every new process. JAX's persistent compilation cache keeps the compiled code,
but finding it needs the trace and the lowering (its key is a hash of the
lowered program). Here a command's whole computation is one function of flat
arrays, compiled once per input signature (shapes, dtypes, static settings)
and its executable stored under the command line's cache folder; later runs
read the executable and call it: no tracing, lowering or compiling.

The key holds the jaxflutter sources' digest, the JAX and jaxlib versions, the
device and the CPU's instruction set, so an edited or upgraded library never
runs a stale program. A file that cannot be read back (another build of XLA, a
truncated write) is compiled again and replaced. The files are pickles: only
this user's own cache folder is read. With the cache switched off
(``JAXFLUTTER_CACHE_DIR=off``) the function is compiled and nothing is written.

Executables are stored on CPU only; elsewhere JAX's persistent compilation
cache (also on) keeps the compiled code.
"""

from __future__ import annotations

import collections
import functools
import hashlib
import pickle
from collections.abc import Callable, Sequence
from pathlib import Path

import jax
import jaxlib
import numpy as np
from jax.experimental import serialize_executable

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


@functools.cache
def _host_features() -> str:
    """The CPU's instruction-set flags (Linux), so a cache shared between unlike hosts
    never loads code built for another CPU; empty where they cannot be read."""
    try:
        with open("/proc/cpuinfo") as f:
            return next((line for line in f if line.startswith("flags")), "")
    except OSError:
        return ""


def _signature(name: str, leaves: Sequence, static: object) -> str:
    digest = hashlib.sha256()
    device = jax.devices()[0]
    parts = [name, _source_digest(), jax.__version__, jaxlib.__version__, _host_features()]
    parts += [device.platform, device.device_kind, repr(static)]
    parts += [f"{x.shape}:{x.dtype}" for x in leaves]
    digest.update("\n".join(parts).encode())
    return digest.hexdigest()[:32]


def stored_call(
    name: str, function: Callable[..., tuple], leaves: Sequence, static: object = ()
) -> tuple:
    """``function(*leaves)`` (a tuple of arrays) through the executable stored for its signature.

    Args:
        name: the program's name (a file name prefix).
        function: a pure function of the array ``leaves`` returning a tuple of arrays;
            everything else it depends on must be in ``static``.
        leaves: the array arguments (NumPy or JAX arrays, or Python numbers).
        static: hashable settings ``function`` closes over (part of the key).
    """
    leaves = [np.asarray(x) for x in leaves]
    key = f"{name}-{_signature(name, leaves, static)}"
    if key in _LOADED:
        _LOADED.move_to_end(key)
    else:
        _LOADED[key] = _load(key, function, leaves)
        while len(_LOADED) > _MAX_LOADED:
            _LOADED.popitem(last=False)
    return tuple(_LOADED[key](*leaves))


#: executables of this process by key, most recently used last: a second call with
#: the same signature reuses one. Bounded, since each holds mappings of JIT code.
_LOADED: collections.OrderedDict[str, Callable] = collections.OrderedDict()
_MAX_LOADED = 8


def _load(key: str, function: Callable, leaves: Sequence[np.ndarray]) -> Callable:
    from . import compilation_cache_dir

    folder = compilation_cache_dir()
    stored = folder is not None and jax.default_backend() == "cpu" and _lapack_ready()
    path = Path(folder) / "programs" / f"{key}.bin" if stored else None
    if path is not None and path.exists():
        try:
            payload, n_in, n_out = pickle.loads(path.read_bytes())
            return serialize_executable.deserialize_and_load(
                payload, _flat_tree(n_in, kwargs=True), _flat_tree(n_out)
            )
        except Exception:  # any unreadable file: compile again and replace it
            pass
    compiled = jax.jit(function).lower(*leaves).compile()
    if path is not None:
        try:
            payload, _, out_tree = serialize_executable.serialize(compiled)
            data = pickle.dumps((payload, len(leaves), out_tree.num_leaves))
            path.parent.mkdir(parents=True, exist_ok=True)
            write_atomically(path, lambda f: f.write(data))
        except (OSError, ValueError, NotImplementedError):  # read-only, or not serialisable
            pass
    return compiled


def _lapack_ready() -> bool:
    """Register XLA's LAPACK kernels (eig, LU) as lowering a program would.

    A stored executable calls them but skips the lowering that registers them:
    without this it would jump to an unregistered kernel. An undetected
    registration (a JAX whose internals moved) means no stored executables.
    """
    try:
        from jax._src.lib import lapack

        lapack._lapack.initialize()
    except (ImportError, AttributeError):
        return False
    return True


def _flat_tree(n: int, kwargs: bool = False):
    """The pytree of ``n`` positional leaves (``(args, {})`` for an executable's inputs)."""
    leaves = (0,) * n
    return jax.tree_util.tree_structure((leaves, {}) if kwargs else leaves)
