"""The package as a user installs it: a wheel built from the project's files, installed into a
fresh virtual environment outside the checkout, runs a scenario that names its vehicles and
route by name, from a folder that holds nothing but the scenario and a user's own vehicle file.

The fresh environment gets the wheel only (``--no-deps --no-index``: no network); the
dependencies (numpy, numba, ...) come from this interpreter's site-packages through a ``.pth``
line, which puts them on ``sys.path`` without running this environment's editable-install hook,
so ``trainsim3d`` itself can only come from the wheel (checked).
"""

from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
# what a wheel build reads: packaging files, the package and the data folders it ships
BUILD_INPUTS = ("pyproject.toml", "setup.py", "MANIFEST.in", "README.md", "LICENSE",
                "trainsim3d", "vehicles", "track", "scenarios")

SCENARIO = """
[meta]
name = "installed wheel check"
source = "trainsim3d test: shipped ss4 and route by name, a user's c80 beside the scenario"

[scenario]
route = "slope_minus12_permille"
start_km = 4.5
start_speed_kmh = 40.0
duration_s = 4.0
output_interval_s = 0.5

[[consist]]
vehicle = "ss4"
[[consist]]
vehicle = "c80"
count = 3

[[driving]]
at_s = 0.0
notch = 0
"""


def _run(cmd, **kw):
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300, **kw)
    assert done.returncode == 0, f"{cmd} failed:\n{done.stdout}\n{done.stderr}"
    return done


def _ignore(folder, names):
    return [n for n in names if n in ("__pycache__", "build") or n.endswith((".nbi", ".nbc"))
            or n.endswith(".egg-info")]


# builds a wheel and installs it into a new virtual environment (70 s on the 2-core machine):
# in the slow suite, which CI runs after the default one
@pytest.mark.slow
def test_wheel_installed_outside_the_checkout_runs_a_scenario_by_names(tmp_path):
    source = tmp_path / "source"
    source.mkdir()
    for name in BUILD_INPUTS:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, source / name, ignore=_ignore)
        else:
            shutil.copy2(src, source / name)
    wheels = tmp_path / "wheels"
    _run([sys.executable, "-m", "pip", "wheel", str(source), "--no-deps", "-q", "-w",
          str(wheels)])
    (wheel,) = wheels.glob("trainsim3d-*.whl")

    env_dir = tmp_path / "env"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    python = env_dir / "bin" / "python"
    if not python.exists():
        pytest.skip("test written for the POSIX venv layout (bin/python)")
    _run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps",
          "--no-index", "-q", str(wheel)])
    purelib = _run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()"
                    "['purelib'])"]).stdout.strip()
    (Path(purelib) / "_trainsim3d_test_dependencies.pth").write_text(
        "\n".join(site.getsitepackages()) + "\n")

    work = tmp_path / "work"
    (work / "vehicles").mkdir(parents=True)
    (work / "scenario.toml").write_text(SCENARIO)
    # a user's own c80 (5 t heavier) in the scenario's folder wins over the shipped one
    c80 = (ROOT / "vehicles" / "c80.toml").read_text()
    assert c80.count("mass_kg = 100000.0") == 1
    (work / "vehicles" / "c80.toml").write_text(c80.replace("mass_kg = 100000.0",
                                                            "mass_kg = 105000.0"))
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "TRAINSIM3D_PATH", "VIRTUAL_ENV")}
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba-cache")
    where = _run([str(python), "-c", "import trainsim3d; print(trainsim3d.__file__)"],
                 cwd=work, env=env).stdout.strip()
    assert Path(where).resolve().is_relative_to(env_dir.resolve()), where

    _run([str(env_dir / "bin" / "trainsim3d"), "run", "scenario.toml", "-o", "out",
          "--no-plots", "--no-progress"], cwd=work, env=env)
    summary = json.loads((work / "out" / "summary.json").read_text())
    assert summary["vehicles"] == 4
    # ss4 184 t (shipped file) + 3 x 105 t (the user's c80): exact sums of the files' masses
    assert summary["train_mass_t"] == pytest.approx(184.0 + 3 * 105.0, rel=1e-12)
    route = Path(summary["route"]).resolve()
    assert route.is_relative_to(env_dir.resolve()) and route.name == "slope_minus12_permille.toml"

    # the other kinds of shipped data by name: a scenario (whose route is a relative path),
    # profiles and a track model, all from inside the installed package
    found = _run([str(python), "-c", (
        "from trainsim3d.scenario import load_scenario\n"
        "from trainsim3d.contact.profiles import available_profiles\n"
        "from trainsim3d.track.support import load_track_model\n"
        "s = load_scenario('passenger_emergency')\n"
        "p = available_profiles()\n"
        "load_track_model('zhai_ballasted')\n"
        "print(s.route_path); print(p['S1002']); print(p['UIC60'])\n")],
        cwd=work, env=env).stdout.split()
    assert [Path(f).name for f in found] == ["level_tangent_10km.toml", "MBench_S1002_v3.prw",
                                             "MBench_UIC60_v3.prr"]
    assert all(Path(f).resolve().is_relative_to(env_dir.resolve()) for f in found), found
