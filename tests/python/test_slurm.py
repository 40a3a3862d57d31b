"""A sharded sweep on a real single-node Slurm cluster.

The test configures munge and Slurm (slurmctld + slurmd on localhost, free ports, everything under a
temporary directory), submits a small sweep with `dlppf sweep --slurm` (a job array of shards and a merge
job that waits for it), waits for the merge, checks that its files equal an unsharded run's, and shuts
the cluster down. tools/setup.sh installs slurm-wlm and munge; where they are absent (or the test does
not run as root, which slurmd needs) it is skipped with the reason.
"""
import json
import os
import pathlib
import shutil
import socket
import subprocess
import time

import pytest

from conftest import DLPPF, oracle_sweep_config

pytestmark = pytest.mark.slow  # the full tier only (conftest.py)

CONFIG = oracle_sweep_config(3, 1, 7)

NEEDED = ["slurmctld", "slurmd", "sbatch", "squeue", "scontrol", "munged", "mungekey"]


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def find(tool):
    return shutil.which(tool) or next((p for p in (f"/usr/sbin/{tool}", f"/usr/bin/{tool}") if os.path.exists(p)), None)


@pytest.fixture()
def cluster(tmp_path):
    missing = [t for t in NEEDED if not find(t)]
    if missing:
        pytest.skip(f"Slurm/munge not installed ({', '.join(missing)} missing): apt install slurm-wlm munge")
    if os.geteuid() != 0:
        pytest.skip("slurmd needs root to start jobs as their user; run the tests as root")
    d = tmp_path / "cluster"
    (d / "state").mkdir(parents=True)
    (d / "spool").mkdir()
    sock = d / "munge.sock"
    subprocess.run([find("mungekey"), "-c", "-k", str(d / "munge.key")], check=True, capture_output=True)
    os.chmod(d / "munge.key", 0o600)
    subprocess.run([find("munged"), "-f", f"--key-file={d / 'munge.key'}", f"--socket={sock}",
                    f"--log-file={d / 'munged.log'}", f"--pid-file={d / 'munged.pid'}",
                    f"--seed-file={d / 'munged.seed'}"], check=True, capture_output=True)
    conf = d / "slurm.conf"
    conf.write_text("\n".join([
        "ClusterName=dlppftest",
        "SlurmctldHost=localhost(127.0.0.1)",
        "SlurmUser=root",
        "SlurmdUser=root",
        f"SlurmctldPort={free_port()}",
        f"SlurmdPort={free_port()}",
        "AuthType=auth/munge",
        f"AuthInfo=socket={sock}",
        "CredType=cred/munge",
        f"StateSaveLocation={d / 'state'}",
        f"SlurmdSpoolDir={d / 'spool'}",
        f"SlurmctldPidFile={d / 'slurmctld.pid'}",
        f"SlurmdPidFile={d / 'slurmd.pid'}",
        f"SlurmctldLogFile={d / 'slurmctld.log'}",
        f"SlurmdLogFile={d / 'slurmd.log'}",
        "ProctrackType=proctrack/linuxproc",
        "TaskPlugin=task/none",
        "SelectType=select/cons_tres",
        "SelectTypeParameters=CR_Core",
        "ReturnToService=2",
        "SchedulerType=sched/backfill",
        "MpiDefault=none",
        "JobAcctGatherType=jobacct_gather/none",
        "AccountingStorageType=accounting_storage/none",
        "JobCompType=jobcomp/none",
        f"NodeName=localhost NodeAddr=127.0.0.1 CPUs={os.cpu_count()} State=UNKNOWN",
        "PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP",
    ]) + "\n")
    env = dict(os.environ, SLURM_CONF=str(conf))
    try:
        subprocess.run([find("slurmctld"), "-f", str(conf), "-c"], check=True, env=env, capture_output=True)
        subprocess.run([find("slurmd"), "-f", str(conf), "-N", "localhost"], check=True, env=env, capture_output=True)
        deadline = time.time() + 60
        while time.time() < deadline:
            p = subprocess.run(["sinfo", "-h", "-o", "%T"], env=env, capture_output=True, text=True)
            if p.returncode == 0 and p.stdout.strip() in ("idle", "mixed", "allocated"):
                break
            time.sleep(0.5)
        else:
            pytest.fail("the single-node cluster did not come up: " + (d / "slurmctld.log").read_text()[-2000:])
        yield env
    finally:
        subprocess.run([find("scontrol"), "shutdown"], env=env, capture_output=True)
        time.sleep(1)
        for pid_file in ("slurmd.pid", "slurmctld.pid", "munged.pid"):
            try:
                os.kill(int((d / pid_file).read_text().strip()), 15)
            except (OSError, ValueError):
                pass


def test_sharded_sweep_on_single_node_slurm(cluster, tmp_path, dlppf):
    work = tmp_path / "work"
    work.mkdir()
    (work / "small.json").write_text(json.dumps(CONFIG))
    # The reference: one machine, no shards.
    ref = subprocess.run([str(DLPPF), "sweep", "--config", "small.json", "--out", "single", "--quiet", "--threads", "2"],
                         cwd=work, capture_output=True, text=True, timeout=600)
    assert ref.returncode == 0, ref.stderr
    # The cluster: 3 shards as a job array, then the merge (afterok).
    t0 = time.time()
    sub = subprocess.run([str(DLPPF), "sweep", "--config", "small.json", "--out", "cluster", "--slurm", "--array-size", "3",
                          "--threads", "1", "--time", "00:20:00"],
                         cwd=work, env=cluster, capture_output=True, text=True, timeout=120)
    assert sub.returncode == 0, sub.stderr
    assert "submitted array job" in sub.stdout and "afterok" in sub.stdout, sub.stdout
    script = (work / "cluster" / "slurm" / "shards.sbatch").read_text()
    assert "#SBATCH --array=0-2" in script and "--shard \"${SLURM_ARRAY_TASK_ID}/3\"" in script, script
    assert "#SBATCH --time=00:20:00" in script
    merge = (work / "cluster" / "slurm" / "merge.sbatch").read_text()
    assert " sweep merge " in merge
    deadline = time.time() + 600
    while time.time() < deadline:
        q = subprocess.run(["squeue", "-h"], env=cluster, capture_output=True, text=True)
        if q.returncode == 0 and not q.stdout.strip():
            break
        time.sleep(1)
    wall = time.time() - t0
    logs = "".join(p.read_text() for p in sorted((work / "cluster" / "slurm").glob("*.out")))
    assert (work / "cluster" / "table3.md").exists(), logs
    for i in range(3):
        assert (work / "cluster" / "shards" / f"shard_{i}_of_3.jsonl").exists()
    for f in ("results/proposed_200.csv", "table3.md", "table4.md", "failures.md"):
        assert (work / "cluster" / f).read_bytes() == (work / "single" / f).read_bytes(), f
    print(f"sharded sweep on the single-node cluster: {wall:.1f} s from submission to merged reports")
