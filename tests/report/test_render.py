"""Rendered trials and trajectory plots, on a real (small) result folder."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from fittsbench.cli import app
from fittsbench.report.render import COLORS, frame_state, frame_times, replay_trial
from fittsbench.report.trajectory_plots import planar_speed

from ..result_folder import make_result_folder

runner = CliRunner()


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_result_folder(tmp_path_factory.mktemp("render"))


def _cli(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    """The real command line in a fresh process (MuJoCo picks its GL backend at import)."""
    full_env = {**os.environ, **(env or {})}
    return subprocess.run(
        [sys.executable, "-m", "fittsbench.cli", *args],
        capture_output=True,
        text=True,
        env=full_env,
        timeout=300,
        check=False,
    )


def _gl_unavailable() -> str | None:
    probe = (
        "import os\n"
        "if not os.environ.get('MUJOCO_GL') and not os.environ.get('DISPLAY'):\n"
        "    os.environ['MUJOCO_GL'] = 'egl'\n"
        "import mujoco\n"
        "mujoco.Renderer(mujoco.MjModel.from_xml_string('<mujoco/>'), 16, 16).close()\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, check=False
    )
    if done.returncode == 0:
        return None
    last = (done.stderr.strip().splitlines() or ["unknown error"])[-1]
    return f"no offscreen OpenGL here (install Mesa EGL: libegl1 libgl1-mesa-dri): {last}"


@pytest.fixture(scope="module")
def needs_gl() -> None:
    reason = _gl_unavailable()
    if reason:
        pytest.skip(reason)


def test_replay_reproduces_the_logged_tcp(folder: Path) -> None:
    replay = replay_trial(folder, 1)
    assert replay.tcp_deviation_m < 1e-9  # re-simulation is exact, not approximate
    assert replay.qpos.shape[1] == replay.env.robot.nq
    assert np.all(np.diff(replay.state_t_s) > 0)


def test_frame_state_matches_the_log_at_its_samples(folder: Path) -> None:
    replay = replay_trial(folder, 0)
    row = replay.log.iloc[len(replay.log) // 2]
    state = frame_state(replay, float(row["t_s"]))
    np.testing.assert_allclose(state.u, [row["u_y"], row["u_z"]], atol=1e-12)
    np.testing.assert_allclose(state.u_h, [row["uh_y"], row["uh_z"]], atol=1e-12)
    assert state.active == int(row["target"])
    times = frame_times(replay.duration_s, 10.0)
    assert times[0] == 0.0 and times[-1] == pytest.approx(replay.duration_s)


@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
def test_still_and_gif(folder: Path, tmp_path: Path, needs_gl: None) -> None:
    from PIL import Image

    still = tmp_path / "still.png"
    done = _cli(
        "render",
        str(folder),
        "--trial",
        "1",
        "--out",
        str(still),
        "--time",
        "1.0",
        "--width",
        "160",
        "--height",
        "120",
    )
    assert done.returncode == 0, done.stderr
    image = np.asarray(Image.open(still).convert("RGB"))
    assert image.shape == (120, 160, 3)
    orange = np.array(COLORS["active"][:3]) * 255
    assert (np.abs(image - orange).sum(axis=2) < 40).any(), "the active target is not drawn"
    gif = tmp_path / "trial.gif"
    done = _cli(
        "render",
        str(folder),
        "--trial",
        "1",
        "--out",
        str(gif),
        "--fps",
        "1",
        "--width",
        "96",
        "--height",
        "72",
    )
    assert done.returncode == 0, done.stderr
    with Image.open(gif) as anim:
        assert anim.n_frames >= 3


def test_without_opengl_one_message_and_exit_2(folder: Path, tmp_path: Path) -> None:
    done = _cli(
        "render",
        str(folder),
        "--trial",
        "0",
        "--out",
        str(tmp_path / "x.png"),
        env={"MUJOCO_GL": "disable"},
    )
    assert done.returncode == 2
    assert "cannot render" in done.stderr and "MUJOCO_GL" in done.stderr
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--trial", "0", "--out", "x.txt"], "no known format"),
        (["--trial", "0", "--out", "x.gif", "--frame", "2"], "make a still"),
        (["--trial", "0", "--out", "x.png", "--frame", "1", "--time", "1"], "not both"),
        (["--trial", "99", "--out", "x.png"], "no trial 99"),
    ],
)
def test_bad_requests_exit_2(folder: Path, tmp_path: Path, args: list[str], message: str) -> None:
    args = [a if not a.startswith("x.") else str(tmp_path / a) for a in args]
    result = runner.invoke(app, ["render", str(folder), *args])
    assert result.exit_code == 2, result.output
    assert message in result.output


def test_plot_trial_writes_a_png(folder: Path, tmp_path: Path) -> None:
    out = tmp_path / "trial.png"
    result = runner.invoke(app, ["plot-trial", str(folder), "--trial", "0", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    result = runner.invoke(
        app, ["plot-trial", str(folder), "--trial", "0", "--out", str(tmp_path / "t.jpg")]
    )
    assert result.exit_code == 2 and ".png" in result.output


def test_planar_speed_of_a_uniform_motion() -> None:
    t = np.linspace(0.0, 2.0, 81)
    xy = np.column_stack([0.03 * t, -0.04 * t])
    np.testing.assert_allclose(planar_speed(t, xy), 0.05, rtol=1e-12)


def test_trajectory_table_has_the_columns_the_plots_use(folder: Path) -> None:
    log = pd.read_parquet(folder / "trajectories.parquet")
    for col in (
        "trial",
        "t_s",
        "target",
        "uh_y",
        "uh_z",
        "ur_y",
        "ur_z",
        "u_y",
        "u_z",
        "tcp_x",
        "tcp_y",
        "tcp_z",
    ):
        assert col in log.columns
