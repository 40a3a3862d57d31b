"""A sweep killed with SIGKILL at random moments, again and again, and resumed each time, ends with the
same results as an uninterrupted run; no report exists until the journal is complete."""
import json
import random
import signal
import subprocess
import time

from conftest import DLPPF, oracle_sweep_config

import pytest

pytestmark = pytest.mark.slow  # the full tier only (conftest.py)

CONFIG = oracle_sweep_config(8, 2, 11)
DETERMINISTIC = ["results/proposed_200.csv", "table3.md", "table4.md", "failures.md"]


def sweep(work, out, *extra):
    return [str(DLPPF), "sweep", "--config", "kill.json", "--out", out, "--quiet", *extra]


def test_sigkill_at_random_points_then_resume_gives_identical_results(tmp_path):
    work = tmp_path
    (work / "kill.json").write_text(json.dumps(CONFIG))
    t0 = time.time()
    ref = subprocess.run(sweep(work, "ref"), cwd=work, capture_output=True, text=True, timeout=900)
    ref_s = time.time() - t0
    assert ref.returncode == 0, ref.stderr
    rng = random.Random(12)
    samples = 16
    per_sample = ref_s / samples
    kills = 0
    journal = work / "killed" / "journal.jsonl"

    def journalled():
        return len(journal.read_text().splitlines()) - 1 if journal.exists() else 0

    for attempt in range(3 * samples):
        p = subprocess.Popen(sweep(work, "killed", "--resume"), cwd=work, stdout=subprocess.DEVNULL,
                             stderr=subprocess.PIPE, text=True)
        # Wait for one more journalled sample, then kill at a random point of the next one.
        before, deadline = journalled(), time.time() + 300
        while p.poll() is None and journalled() <= before and time.time() < deadline:
            time.sleep(0.02)
        if p.poll() is None:
            time.sleep(rng.uniform(0.0, 0.6) * per_sample)
        if p.poll() is None:
            p.send_signal(signal.SIGKILL)
            p.wait()
            kills += 1
            # Killed mid-run: never a report next to an incomplete journal.
            if journalled() < samples:
                assert not (work / "killed" / "table3.md").exists()
            continue
        assert p.returncode == 0, p.stderr.read()
        break
    else:
        raise AssertionError("the sweep never finished")
    assert kills >= 10, f"only {kills} kills: the sweep finished too fast to test"
    for f in DETERMINISTIC:
        assert (work / "killed" / f).read_bytes() == (work / "ref" / f).read_bytes(), f
    lines = journal.read_text().splitlines()
    assert len(lines) == 1 + samples and all(l.startswith("{") for l in lines)
    print(f"{kills} SIGKILLs, resumed each time: results identical to the uninterrupted run")
