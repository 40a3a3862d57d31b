"""Shared fixtures: the dlppf binary built by tools/setup.sh; the test tiers (`slow`)."""
import os
import pathlib
import subprocess
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DLPPF = ROOT / "build" / "bin" / "dlppf"

# Fixtures that take seconds to minutes (a trained detector, the simulated rig's calibration, a tiny training
# set): the tests that use them are slow.
SLOW_FIXTURES = {"detector_model", "calibrated", "tiny_data"}


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: more than a few seconds on 2 cores; left out of the fast tier "
                                       "(bash tools/test.sh --fast runs pytest -m 'not slow')")


def pytest_collection_modifyitems(config, items):
    for item in items:
        if SLOW_FIXTURES & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.slow)


@pytest.fixture(scope="session")
def dlppf():
    if not DLPPF.exists():
        pytest.fail(f"{DLPPF} not built (run bash tools/setup.sh)")

    def run(*args, check=True):
        proc = subprocess.run([str(DLPPF), *map(str, args)], capture_output=True, text=True, timeout=600)
        if check and proc.returncode != 0:
            raise AssertionError(f"dlppf {' '.join(map(str, args))} failed ({proc.returncode}): {proc.stderr}")
        return proc

    return run


@pytest.fixture(scope="session")
def exported_objects(dlppf, tmp_path_factory):
    out = tmp_path_factory.mktemp("objects")
    dlppf("objects", "export", "--out", out)
    return out


@pytest.fixture(scope="session")
def calibrated(dlppf, tmp_path_factory):
    """The simulated rig's calibration measurements (root/meas) and `dlppf calibrate all`'s results
    (root/res); returns (root, calibrate's stdout)."""
    root = tmp_path_factory.mktemp("calib")
    dlppf("simulate", "calibration", "--out", root / "meas")
    proc = dlppf("calibrate", "all", "--input", root / "meas", "--out", root / "res")
    return root, proc.stdout


@pytest.fixture(scope="session")
def detector_model():
    """The default compact detector (trained by tools/detector.sh when missing, then cached)."""
    p = subprocess.run(["bash", str(ROOT / "tools" / "detector.sh")], capture_output=True, text=True, timeout=3600)
    assert p.returncode == 0, p.stderr
    model = pathlib.Path(p.stdout.strip().splitlines()[-1])
    assert (model / "compact.onnx").exists() and (model / "best.pt").exists()
    return model


def oracle_sweep_config(steps, repeats, seed):
    """A small sweep config: the duck, `steps` turntable steps x `repeats`, proposed_200 located by its GT
    box (no trained detector needed), on the nominal calibration."""
    return {
        "format": "dlppf-sweep-1",
        "protocol": {"objects": [3], "steps": steps, "step_deg": 30, "seed": seed},
        "calibration": "nominal",
        "defaults": {"repeats": repeats, "quick_repeats": repeats},
        "configurations": [
            {"name": "proposed_200", "view": "move", "distance_mm": 200, "locate": "oracle", "crop": "size"}
        ],
    }


def start_server(out, port_file, *args):
    """Starts `dlppf serve --port 0` writing to `out` and waits (up to 60 s) for its port file; returns
    (url, process). The caller stops the process."""
    proc = subprocess.Popen([str(DLPPF), "serve", "--port", "0", "--port-file", str(port_file), "--out", str(out),
                             *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    for _ in range(600):
        if port_file.exists() or proc.poll() is not None:
            break
        time.sleep(0.1)
    assert port_file.exists(), proc.stderr.read() if proc.poll() is not None else "no port file"
    return f"http://127.0.0.1:{int(port_file.read_text())}/RPC2", proc
