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

from ..models.camber_section import MAX_CAMBER_MODES, CamberSection, camber_section
from ..models.section import Section, parse_dofs, thin_plate_section
from ..solve.flutter import DEFAULT_OPTIONS

AERO_CHOICES = ("fit", "jones", "exact", "quasi-steady")

#: A command solves one section, so compiling its program costs far more than
#: running it: the Routh arrays are evaluated in loops (the same arithmetic), and
#: the implicit derivative, which no command takes, is not traced.
SINGLE_SOLVE = DEFAULT_OPTIONS._replace(rolled_routh=True, differentiable=False)


def finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def float_list(text: str) -> tuple[float, ...]:
    """``1.2`` or ``1.2,2.5,3``: one or more finite numbers, comma separated."""
    parts = [p.strip() for p in text.split(",")]
    if not parts or any(not p for p in parts):
        raise argparse.ArgumentTypeError(f"not a comma-separated list of numbers: {text!r}")
    return tuple(finite_float(p) for p in parts)


def bounded_int(text: str, low: int, high: int | None = None) -> int:
    """An integer option's value in ``[low, high]`` (no upper bound when ``high`` is None)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if high is None and value < low:
        raise argparse.ArgumentTypeError(f"must be >= {low}, got {value}")
    if high is not None and not low <= value <= high:
        raise argparse.ArgumentTypeError(f"must be in [{low}, {high}], got {value}")
    return value


def camber_mode_count(text: str) -> int:
    return bounded_int(text, 1, MAX_CAMBER_MODES)


def add_camber_mode_options(parser: argparse.ArgumentParser) -> None:
    """``--camber-modes N`` and ``--camber-shape`` (user polynomials)."""
    parser.add_argument(
        "--camber-modes",
        type=camber_mode_count,
        default=None,
        metavar="N",
        help=f"camber modes psi_2 .. psi_(N+1) (monic Legendre), 1 to {MAX_CAMBER_MODES} "
        "(default 1, the paper's x^2 - 1/3); --wd then takes N values",
    )
    parser.add_argument(
        "--camber-shape",
        action="append",
        type=float_list,
        default=None,
        metavar="C0,C1,C2,...",
        help="a camber mode of your own: polynomial coefficients in x/b, ascending, degree "
        ">= 2 (repeat for several; replaces the Legendre modes; write --camber-shape=-0.5,0,1 "
        "when the first is negative)",
    )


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
        default=None,
        help="active dofs, comma separated (plunge, pitch, camber, camber3, ...; default all)",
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
        type=str if grid else float_list,
        default=None,
        metavar="WD[,W3,...]",
        help="omega_delta / omega_alpha, one per camber mode (needed with camber; camber "
        "alone: default 1, speeds V/(b omega_delta))",
    )
    add_camber_mode_options(parser)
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
        "--rd2",
        type=float_list,
        default=None,
        metavar="RD2[,R3,...]",
        help="camber inertia r_n^2, one per camber mode (default thin plate: 4/45, 4/175, ...)",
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
    "camber_frequency_ratios": "--wd",
    "camber_shapes": "--camber-shape",
    "camber_inertia": "--rd2",
    "camber_coupling": "--rd2",
    "camber_modes": "--camber-modes",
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


def section_from_args(args: argparse.Namespace, **ratios: Any) -> Section | CamberSection:
    """Build the section the options describe; ``ratios`` override ``--wz``/``--wd``.

    One camber mode (the default) gives the paper's :class:`Section`; ``--camber-modes N``
    or ``--camber-shape`` a :class:`~jaxflutter.models.camber_section.CamberSection`.

    Raises:
        ValueError: naming the option (``--wz: plunge_frequency_ratio (wz) must ...``).
    """
    if args.kappa is None:
        raise ValueError("--kappa (inverse mass ratio pi rho b^2 / m, > 0) is required")
    shapes = getattr(args, "camber_shape", None)
    n_modes = getattr(args, "camber_modes", None)
    if shapes and n_modes is not None and n_modes != len(shapes):
        raise ValueError(
            f"--camber-modes: {n_modes} differs from the {len(shapes)} --camber-shape given"
        )
    n_modes = len(shapes) if shapes else (n_modes or 1)
    wz = ratios.get("wz", args.wz)
    wd = ratios.get("wd", args.wd)
    wd = None if wd is None else tuple(np.atleast_1d(np.asarray(wd, dtype=float)).tolist())
    rd2 = args.rd2
    for option, values in (("--wd", wd), ("--rd2", rd2)):
        if values is not None and len(values) != n_modes:
            raise ValueError(
                f"{option}: give one value per camber mode ({n_modes}, --camber-modes), "
                f"got {len(values)}"
            )
    if n_modes == 1 and not shapes:
        return _paper_section(args, wz, None if wd is None else wd[0], rd2)
    names = ("plunge", "pitch") + tuple(
        "camber" if i == 0 else f"camber{i + 2}" for i in range(n_modes)
    )
    try:
        dofs = _parse_names(args.dofs, names)
    except ValueError as err:
        raise ValueError(f"--dofs: {err}") from None
    if "plunge" in dofs and wz is None:
        raise ValueError("--wz (omega_zeta/omega_alpha, > 0) is required when plunge is active")
    if wd is None:
        raise ValueError(
            f"--wd (one omega_n/omega_alpha per camber mode, {n_modes} values) is required"
        )
    try:
        return camber_section(
            args.a,
            args.kappa,
            1.0 if wz is None else wz,
            wd,
            camber_modes=None if shapes else n_modes,
            camber_shapes=shapes,
            dofs=dofs,
            structural_damping=args.gs,
            x_alpha=args.xa,
            r_alpha2=args.ra2,
            camber_radii=rd2,
        )
    except (ValueError, TypeError, OverflowError) as err:
        raise name_option(_without_index(err), SECTION_OPTIONS) from None


def _without_index(err: Exception) -> ValueError:
    """``camber_shapes[1] must ...`` -> ``--camber-shape (number 2): must ...``."""
    text = str(err)
    match = re.match(r"camber_shapes\[(\d+)\] (.*)", text)
    if match:
        return ValueError(f"--camber-shape (number {int(match.group(1)) + 1}): {match.group(2)}")
    return ValueError(text)


def _parse_names(dofs: str | None, names: tuple[str, ...]) -> tuple[str, ...]:
    if dofs is None:
        return names
    chosen = [d.strip() for d in dofs.split(",") if d.strip()]
    if not chosen:
        raise ValueError(f"name at least one of {', '.join(names)}")
    for d in chosen:
        if d not in names:
            raise ValueError(f"unknown dof {d!r}; allowed: {', '.join(names)}")
    return tuple(d for d in names if d in chosen)


def _paper_section(args: argparse.Namespace, wz: Any, wd: Any, rd2: Any) -> Section:
    try:
        dofs = parse_dofs("plunge,pitch,camber" if args.dofs is None else args.dofs)
    except ValueError as err:
        raise name_option(err, SECTION_OPTIONS) from None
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
            r_delta2=None if rd2 is None else rd2[0],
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
    from ..aero.lags import LAG_APPROXIMATIONS
    from ..solve.statespace import QUASI_STEADY

    if name == "quasi-steady":
        return QUASI_STEADY
    if name == "exact":
        raise ValueError("--aero exact has no state-space form; use --method vg or pk")
    return LAG_APPROXIMATIONS[name]


def positive_speed(name: str, value: float) -> float:
    """``value`` if it is a finite speed ``V/(b omega_alpha) > 0``, else ``ValueError``."""
    return check_positive(name, value, "a speed V/(b omega_alpha)")


def altitude_range(text: str) -> np.ndarray:
    """``START:STOP:N``: N altitudes (m) from START to STOP, inside the ISA's 0 .. 20000 m."""
    parts = text.split(":")
    try:
        start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
    except (ValueError, IndexError):
        raise argparse.ArgumentTypeError(
            f"expected START:STOP:N (metres, metres, count), got {text!r}"
        ) from None
    if len(parts) != 3 or count < 1 or not 0 <= start <= 20000 or not 0 <= stop <= 20000:
        raise argparse.ArgumentTypeError(
            f"expected START:STOP:N with altitudes in [0, 20000] m and N >= 1, got {text!r}"
        )
    return np.linspace(start, stop, count)
