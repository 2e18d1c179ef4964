"""Sweeps: equal to single solves, identical when sharded over two devices, CLI errors."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import jaxflutter as jf
from jaxflutter.cli import main
from jaxflutter.sweep import sweep

WZ = np.array([0.5, 1.0, 2.0])
WD = np.array([0.1, 0.5, 1.5, 2.8])


def test_sweep_equals_loop_of_single_solves():
    result = sweep(wz=WZ, wd=WD, chunk_size=5)  # chunks smaller than the grid, last one padded
    assert result.speed.shape == (3, 4)
    for iz, wz in enumerate(WZ):
        for i_d, wd in enumerate(WD):
            one = jf.flutter_speed(jf.thin_plate_section(0.0, 0.2, wz, wd), jf.FIT8)
            assert result.speed[iz, i_d] == pytest.approx(float(one.speed), rel=1e-12)
            assert result.kind[iz, i_d] == int(one.kind)
            assert result.status[iz, i_d] == int(one.status)
    assert result.kind[1, -1] == jf.Kind.DIVERGENCE  # region D on wz = 1 (Sec. 4.3 iii)


SHARDED = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    import jax
    from jaxflutter.sweep import sweep
    r = sweep(wz=np.array({wz}), wd=np.array({wd}), chunk_size={chunk})
    print(json.dumps(dict(devices=jax.device_count(), speed=r.speed.tolist(),
                          kind=r.kind.tolist())))
    """
)


@pytest.mark.parametrize(
    ("wz", "wd", "chunk"),
    [(WZ, WD, 6), (np.linspace(0.3, 2.0, 20), np.linspace(0.1, 2.8, 30), 600)],
    ids=["small-chunks", "600-point-chunk"],
)
def test_two_host_devices_equal_one_device(wz, wd, chunk):
    """Two fake CPU devices (a subprocess, since the device count is fixed at JAX start-up)
    give the one-device surface exactly; the timeout turns a hang into a failure. A chunk
    of 600 points once deadlocked jaxlib's batched LAPACK kernels across the two devices
    (the sweep now keeps host work on one device)."""
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=2")
    code = SHARDED.format(wz=wz.tolist(), wd=wd.tolist(), chunk=chunk)
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    sharded = json.loads(proc.stdout.strip().splitlines()[-1])
    assert sharded["devices"] == 2
    single = sweep(wz=wz, wd=wd, chunk_size=chunk)
    np.testing.assert_array_equal(np.array(sharded["kind"]), single.kind)
    np.testing.assert_allclose(np.array(sharded["speed"]), single.speed, rtol=1e-12)


def test_sweep_command_writes_npz(tmp_path, capsys):
    out = tmp_path / "surface.npz"
    png = tmp_path / "surface.png"
    code = main(
        ["sweep", "--wd", "0.1:1.5:3", "--wz", "0.5:1:2", "--out", str(out), "--plot", str(png)]
    )
    assert code == 0  # every point of this grid converges (exit 1 would flag one that did not)
    data = np.load(out)
    assert data["speed"].shape == (2, 3) and data["kind"].shape == (2, 3)
    np.testing.assert_allclose(data["wd"], [0.1, 0.8, 1.5])
    assert png.exists()


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--wd", "0.1:2"], "--wd must be"),
        (["--wz", "a:b:3"], "--wz must be"),
        (["--kappa", "-1"], "--kappa: kappa"),
        (["--wd", "0:1:3"], "--wd: camber_frequency_ratio"),
        (["--vmax", "-1"], "--vmax"),
    ],
)
def test_sweep_bad_input(tmp_path, capsys, args, needle):
    code = main(["sweep", *args, "--out", str(tmp_path / "x.npz")])
    _, err = capsys.readouterr()
    assert code == 2 and needle in err and err.count("\n") == 1
    assert err.startswith("jaxflutter sweep: error: ") and not (tmp_path / "x.npz").exists()


def test_sweep_unwritable_out_fails_before_the_sweep(tmp_path, capsys, monkeypatch):
    """The npz was written after the whole sweep, so a bad --out lost the run."""
    import jaxflutter.sweep

    def no_sweep(*args, **kwargs):
        raise AssertionError("swept before checking --out")

    monkeypatch.setattr(jaxflutter.sweep, "sweep", no_sweep)
    code = main(["sweep", "--wd", "0.1:1.5:3", "--out", str(tmp_path / "missing" / "s.npz")])
    _, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1
    assert err.startswith("jaxflutter sweep: error: --out ") and "does not exist" in err


def test_progress_in_a_log_is_one_line_per_chunk(capsys):
    """With stderr not a terminal (a log, or pytest's capture), progress is a plain line per
    chunk with the percentage, and no rate when no time has passed."""
    import time

    from jaxflutter.sweep import _progress_bar

    _progress_bar(2048, 4096, time.perf_counter() - 2.0)
    _progress_bar(4096, 4096, time.perf_counter() + 1.0)
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith("sweep: 2048/4096 points (50%), ") and lines[0].endswith("points/s")
    assert lines[1] == "sweep: 4096/4096 points (100%)"


def test_one_wz_keeps_the_iz_id_shape():
    """One wz value gives [1, n_wd] (the documented [iz, id]); a range of kappa adds its axis
    in front. Each point is the single-section solve (a consistency check of the layout)."""
    wd = np.array([0.1, 0.5])
    row = sweep(wz=1.0, wd=wd, chunk_size=4)
    assert row.speed.shape == (1, 2)
    cube = sweep(kappa=[0.1, 0.2], wz=1.0, wd=wd, chunk_size=4)
    assert cube.speed.shape == (2, 1, 2)
    for ik, kappa in enumerate([0.1, 0.2]):
        for i_d, w in enumerate(wd):
            one = jf.flutter_speed(jf.thin_plate_section(0.0, kappa, 1.0, w), jf.FIT8)
            assert cube.speed[ik, 0, i_d] == pytest.approx(float(one.speed), rel=1e-12)
