"""Options and checks shared by the sub-commands: section options, JSON output, output paths."""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import tempfile
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from ..section import Section, parse_dofs, thin_plate_section

AERO_CHOICES = ("fit", "jones", "exact", "quasi-steady")


def finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def add_section_options(
    parser: argparse.ArgumentParser, *, grid: bool = False, design: bool = False
) -> None:
    """The section options; with ``grid``, ``--wz``/``--wd`` are strings parsed later.

    ``design``: the command also takes ``--design``, which replaces them (``--kappa``
    is then required only without it).
    """
    ratio = str if grid else finite_float
    required = "required, unless --design" if design else "required"
    parser.add_argument(
        "--dofs",
        default="plunge,pitch,camber",
        help="active dofs, comma separated (plunge, pitch, camber)",
    )
    parser.add_argument(
        "--a",
        type=finite_float,
        default=0.0,
        help="elastic axis aft of mid-chord, semi-chords, |a| < 1",
    )
    parser.add_argument(
        "--kappa",
        type=finite_float,
        default=None,
        help=f"inverse mass ratio pi rho b^2 / m, > 0 ({required})",
    )
    parser.add_argument(
        "--wz", type=ratio, default=None, help="omega_zeta / omega_alpha (needed with plunge)"
    )
    parser.add_argument(
        "--wd",
        type=ratio,
        default=None,
        help="omega_delta / omega_alpha (needed with camber; camber alone: default 1, "
        "speeds V/(b omega_delta))",
    )
    add_inertia_options(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def add_inertia_options(parser: argparse.ArgumentParser) -> None:
    """``--xa``, ``--ra2``, ``--rd2`` (overrides of the thin plate) and ``--gs``."""
    parser.add_argument(
        "--xa",
        type=finite_float,
        default=None,
        help="static unbalance x_alpha (default thin plate: -a)",
    )
    parser.add_argument(
        "--ra2", type=finite_float, default=None, help="r_alpha^2 (default thin plate: 1/3 + a^2)"
    )
    parser.add_argument(
        "--rd2", type=finite_float, default=None, help="r_delta^2 (default thin plate: 4/45)"
    )
    parser.add_argument(
        "--gs",
        type=finite_float,
        default=0.0,
        help="structural damping g_s on every dof, in [0, 1) (default 0)",
    )


#: the section fields (as the library's messages name them) and the option that sets each.
SECTION_OPTIONS = {
    "a": "--a",
    "kappa": "--kappa",
    "plunge_frequency_ratio": "--wz",
    "camber_frequency_ratio": "--wd",
    "x_alpha": "--xa",
    "r_alpha2": "--ra2",
    "r_delta2": "--rd2",
    "structural_damping": "--gs",
    "damping_plunge": "--gs",
    "damping_pitch": "--gs",
    "damping_camber": "--gs",
    "dofs": "--dofs",
}


def name_option(err: Exception, options: Mapping[str, str]) -> ValueError:
    """``err`` as a ValueError whose message starts with the options that caused it.

    The library names its parameters (``plunge_frequency_ratio (wz) must be ...``,
    ``x_alpha, r_alpha2: the mass matrix ...``); a user typed ``--wz`` or ``--xa``.
    The options of the parameters that open the message are put in front; a
    message that names none, or names the option already, is returned unchanged.
    """
    text = str(err)
    head = text.split(":", 1)[0] if ":" in text else ""
    names = [n.strip() for n in head.split(",")]
    if head and all(n in options for n in names):  # "x_alpha, r_alpha2: ..."
        opts = list(dict.fromkeys(options[n] for n in names))
    else:
        first = text.split(maxsplit=1)[0].rstrip(":,") if text.strip() else ""
        opts = [options[first]] if first in options else []
    if not opts or any(re.search(rf"(?<![\w-]){re.escape(o)}(?![\w-])", text) for o in opts):
        return ValueError(text)
    return ValueError(f"{', '.join(opts)}: {text}")


def section_from_args(args: argparse.Namespace, **ratios: Any) -> Section:
    """Build the section the options describe; ``ratios`` override ``--wz``/``--wd``.

    Raises:
        ValueError: naming the option (``--wz: plunge_frequency_ratio (wz) must ...``).
    """
    try:
        dofs = parse_dofs(args.dofs)
    except ValueError as err:
        raise name_option(err, SECTION_OPTIONS) from None
    if args.kappa is None:
        raise ValueError("--kappa (inverse mass ratio pi rho b^2 / m, > 0) is required")
    wz = ratios.get("wz", args.wz)
    wd = ratios.get("wd", args.wd)
    if "plunge" in dofs and wz is None:
        raise ValueError("--wz (omega_zeta/omega_alpha, > 0) is required when plunge is active")
    if dofs == ("camber",) and wd is None:
        wd = 1.0  # camber alone: omega_delta is the reference frequency
    if "camber" in dofs and wd is None:
        raise ValueError("--wd (omega_delta/omega_alpha, > 0) is required when camber is active")
    try:
        section = thin_plate_section(
            args.a,
            args.kappa,
            1.0 if wz is None else wz,
            1.0 if wd is None else wd,
            dofs=dofs,
            structural_damping=args.gs,
            x_alpha=args.xa,
            r_alpha2=args.ra2,
            r_delta2=args.rd2,
        )
    except (ValueError, TypeError, OverflowError) as err:
        raise name_option(err, SECTION_OPTIONS) from None
    return section


def finite_or_none(x: Any) -> float | None:
    """A float, or None where it is NaN or infinite (JSON has no NaN)."""
    x = float(np.asarray(x))
    return x if math.isfinite(x) else None


def fmt(x: float | None, spec: str = ".6f") -> str:
    """``x`` formatted with ``spec`` for the text reports, ``-`` where it is None."""
    return "-" if x is None else format(x, spec)


def to_json(obj: Any) -> Any:
    """``obj`` as plain JSON values: NaN and infinity become None (``null``).

    NumPy and JAX scalars and arrays become Python numbers and lists, tuples
    become lists, complex numbers ``[re, im]``. Anything else is a programming
    error, reported as such (not as bad input).
    """
    if obj is None or isinstance(obj, str | bool | np.bool_):
        return bool(obj) if isinstance(obj, np.bool_) else obj
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        return finite_or_none(obj)
    if isinstance(obj, complex | np.complexfloating):
        return [finite_or_none(obj.real), finite_or_none(obj.imag)]
    if isinstance(obj, Mapping):
        return {str(k): to_json(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_json(v) for v in obj]
    if hasattr(obj, "__array__"):  # NumPy or JAX array
        return to_json(np.asarray(obj).tolist())
    raise RuntimeError(f"bug: {type(obj).__name__} in the JSON output")


def print_json(obj: Any) -> None:
    """Print ``obj`` as one JSON object, ``null`` where a value is NaN or infinite.

    ``allow_nan=False`` after :func:`to_json`: a NaN that slips through is a bug,
    and fails loudly rather than writing the non-standard ``NaN`` token.
    """
    print(json.dumps(to_json(obj), allow_nan=False))


def _image_formats() -> dict[str, str]:
    from matplotlib.backend_bases import FigureCanvasBase

    return FigureCanvasBase.get_supported_filetypes()


def check_output(option: str, path: str | None, suffixes: Iterable[str] | None = None) -> None:
    """Before any work: ``path`` (given with ``option``) can be written.

    Its folder must exist and take a new file, ``path`` must not be a folder, and
    its extension must be one of ``suffixes`` (lower case, with the dot); the
    default is the image formats matplotlib writes. Raises ``ValueError``
    naming ``option``; a missing ``path`` (option not given) passes.
    """
    if path is None:
        return
    if suffixes is None:
        suffixes = tuple(f".{ext}" for ext in sorted(_image_formats()))
    suffixes = tuple(suffixes)
    ext = os.path.splitext(path)[1].lower()
    if ext not in suffixes:
        raise ValueError(
            f"{option} {path!r}: the file name must end in {', '.join(suffixes)}"
            + (f", got {ext!r}" if ext else " (no extension given)")
        )
    if os.path.isdir(path):
        raise ValueError(f"{option} {path!r} is a folder; give a file name")
    folder = os.path.dirname(os.path.abspath(path))
    _check_folder(option, path, folder)
    if os.path.exists(path) and not os.access(path, os.W_OK):
        raise ValueError(f"{option} {path!r}: the file exists and is not writable")
    _check_writable_folder(option, path, folder)


def check_output_folder(option: str, path: str) -> None:
    """Before any work: ``path`` is a writable folder, or one its existing parent can hold."""
    if os.path.exists(path):
        if not os.path.isdir(path):
            raise ValueError(f"{option} {path!r} exists and is not a folder")
        _check_writable_folder(option, path, path)
        return
    parent = os.path.dirname(os.path.abspath(path))
    _check_folder(option, path, parent)
    _check_writable_folder(option, path, parent)


def _check_folder(option: str, path: str, folder: str) -> None:
    if not os.path.isdir(folder):
        what = "is not a folder" if os.path.exists(folder) else "does not exist"
        raise ValueError(f"{option} {path!r}: {folder!r} {what}")


def _check_writable_folder(option: str, path: str, folder: str) -> None:
    # A real write: os.access says yes to root on read-only places such as /proc.
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as err:
        raise ValueError(
            f"{option} {path!r}: cannot write in {folder!r} ({err.strerror or err})"
        ) from None


def first_line(doc: str | None) -> str:
    """A docstring's first line as plain ``--help`` text (no reST literal backticks)."""
    return (doc or "").splitlines()[0].replace("``", "")


def check_positive(option: str, value: float, what: str = "") -> float:
    """``value`` (from ``option``) if it is finite and > 0, else ``ValueError`` naming it."""
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{option} must be {what or 'a number'} > 0, got {value:g}")
    return value


#: What each ``--aero`` choice means, in the help text of the commands that offer it.
AERO_MEANINGS = {
    "fit": "high-order Wagner lag fit",
    "jones": "R. T. Jones two-term",
    "exact": "Theodorsen C(k) (frequency domain only)",
    "quasi-steady": "no wake",
}


def add_aero_option(parser: argparse.ArgumentParser, choices=AERO_CHOICES, default="fit") -> None:
    meanings = ", ".join(f"{name} = {AERO_MEANINGS[name]}" for name in choices)
    parser.add_argument(
        "--aero",
        default=default,
        choices=choices,
        help=f"wake model (default {default}): {meanings}",
    )


def lags_from_name(name: str):
    """The state-space wake model called ``name`` (``exact`` has no state-space form)."""
    from ..lags import LAG_APPROXIMATIONS
    from ..statespace import QUASI_STEADY

    if name == "quasi-steady":
        return QUASI_STEADY
    if name == "exact":
        raise ValueError("--aero exact has no state-space form; use --method vg or pk")
    return LAG_APPROXIMATIONS[name]


def positive_speed(name: str, value: float) -> float:
    """``value`` if it is a finite speed ``V/(b omega_alpha) > 0``, else ``ValueError``."""
    return check_positive(name, value, "a speed V/(b omega_alpha)")
