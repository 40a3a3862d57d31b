"""A full disk (issue 11): dlppf writing onto a small tmpfs, mounted in a private mount namespace
(`unshare -rm`, so no root and no cleanup are needed), gives one clear error naming the file and the
cause, exit code 2, and leaves nothing half-written: no temporary file, no truncated JSON/PNG, no partial
journal line. A sweep whose disk fills up mid-run resumes, once space is freed, to the results of an
uninterrupted run."""
import json
import pathlib
import subprocess

import cv2
import pytest

from conftest import DLPPF, oracle_sweep_config

DETERMINISTIC = ["results/proposed_200.csv", "table3.md", "table4.md", "failures.md"]


def _namespaces_work(tmp_path):
    d = tmp_path / "probe"
    d.mkdir()
    try:
        p = subprocess.run(["unshare", "-rm", "sh", "-c", f"mount -t tmpfs -o size=64k tmpfs '{d}'"],
                           capture_output=True, timeout=30)
    except FileNotFoundError:
        return False
    return p.returncode == 0


@pytest.fixture()
def in_namespace(tmp_path):
    if not _namespaces_work(tmp_path):
        pytest.skip("cannot mount a tmpfs in a user + mount namespace here (unshare -rm)")

    def run(script, **env):
        return subprocess.run(["unshare", "-rm", "bash", "-c", script], capture_output=True, text=True, timeout=900,
                              env={"PATH": "/usr/bin:/bin", "DLPPF": str(DLPPF), **{k: str(v) for k, v in env.items()}})
    return run


def _one_error_line(stderr, *needles):
    lines = [l for l in stderr.splitlines() if l.strip()]
    assert len(lines) == 1, stderr
    for n in needles:
        assert n in lines[0], lines[0]
    assert "Traceback" not in stderr and "terminate called" not in stderr


def _complete(folder):
    """Every file is whole: no temporary left, JSON parses, PNG decodes."""
    files = [p for p in folder.rglob("*") if p.is_file()]
    assert not [p for p in files if ".tmp." in p.name], files
    for p in files:
        if p.suffix == ".json":
            json.loads(p.read_text())
        elif p.suffix == ".png":
            assert cv2.imread(str(p), cv2.IMREAD_UNCHANGED) is not None, p
    return files


def test_dataset_writer_on_a_full_disk(in_namespace, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    disk = tmp_path / "disk"
    disk.mkdir()
    p = in_namespace('mount -t tmpfs -o size=3m tmpfs "$DISK" || exit 99\n'
                     '"$DLPPF" simulate turntable --out "$DISK/ds" --objects 3 --steps 2 --repeats 1 --distances 0.2 '
                     '--quiet > /dev/null 2> "$OUT/err"\n'
                     'rc=$?; cp -a "$DISK/." "$OUT/snapshot"; exit $rc', DISK=disk, OUT=out)
    assert p.returncode == 2, (p.returncode, p.stderr)
    _one_error_line((out / "err").read_text(), "No space left on device", str(disk))
    # The dataset is built in DIR.partial and renamed into place when complete (the error names the image
    # that did not fit), so a failed run leaves neither DIR nor DIR.partial.
    assert "ds.partial" in (out / "err").read_text()
    assert not _complete(out / "snapshot")
    assert not list((out / "snapshot").iterdir())


def test_results_writer_on_a_full_disk_leaves_no_file(in_namespace, tmp_path):
    ds = tmp_path / "ds"
    subprocess.run([str(DLPPF), "simulate", "turntable", "--out", str(ds), "--objects", "3", "--steps", "1",
                    "--repeats", "1", "--distances", "0.2", "--no-masks", "--quiet"], check=True, capture_output=True)
    out = tmp_path / "out"
    out.mkdir()
    disk = tmp_path / "disk"
    disk.mkdir()
    p = in_namespace('mount -t tmpfs -o size=64k tmpfs "$DISK" || exit 99\n'
                     'dd if=/dev/zero of="$DISK/filler" bs=4k 2> /dev/null\n'
                     '"$DLPPF" results from-gt --dataset "$DS" --split test_hand200 --out "$DISK/r.csv" 2> "$OUT/err"\n'
                     'rc=$?; ls -A "$DISK" > "$OUT/listing"; exit $rc', DISK=disk, OUT=out, DS=ds)
    assert p.returncode == 2, (p.returncode, p.stderr)
    _one_error_line((out / "err").read_text(), "r.csv", "No space left on device")
    assert (out / "listing").read_text().split() == ["filler"]


@pytest.mark.slow
def test_sweep_whose_disk_fills_mid_run_resumes_to_identical_results(in_namespace, tmp_path):
    (tmp_path / "full.json").write_text(json.dumps(oracle_sweep_config(8, 2, 11)))
    ref = subprocess.run([str(DLPPF), "sweep", "--config", "full.json", "--out", "ref", "--quiet"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=900)
    assert ref.returncode == 0, ref.stderr
    out = tmp_path / "out"
    out.mkdir()
    disk = tmp_path / "disk"
    disk.mkdir()
    # The sweep starts with room; once 3 samples are journalled the disk is filled up to the last byte.
    script = '''mount -t tmpfs -o size=64m tmpfs "$DISK" || exit 99
cd "$WORK"
"$DLPPF" sweep --config full.json --out "$DISK/s" --quiet 2> "$OUT/err1" &
pid=$!
while [ "$(wc -l < "$DISK/s/journal.jsonl" 2> /dev/null || echo 0)" -lt 4 ] && kill -0 $pid 2> /dev/null; do sleep 0.05; done
dd if=/dev/zero of="$DISK/filler" bs=16k 2> /dev/null
wait $pid; echo $? > "$OUT/rc1"
cp -a "$DISK/s" "$OUT/after_full"
rm "$DISK/filler"
"$DLPPF" sweep --config full.json --out "$DISK/s" --resume --quiet 2> "$OUT/err2"; echo $? > "$OUT/rc2"
cp -a "$DISK/s" "$OUT/resumed"
'''
    p = in_namespace(script, DISK=disk, OUT=out, WORK=tmp_path)
    assert p.returncode == 0, p.stderr
    rc1 = int((out / "rc1").read_text())
    if rc1 == 0:
        pytest.fail("the sweep finished before the disk filled: make the config larger")
    assert rc1 == 2
    _one_error_line((out / "err1").read_text(), "No space left on device")
    # Nothing half-written: whole journal lines only, and no report beside an incomplete journal.
    lines = (out / "after_full" / "journal.jsonl").read_text().split("\n")
    assert lines[-1] == ""
    for line in lines[:-1]:
        json.loads(line)
    assert not (out / "after_full" / "table3.md").exists()
    _complete(out / "after_full")
    assert int((out / "rc2").read_text()) == 0, (out / "err2").read_text()
    for f in DETERMINISTIC:
        assert (out / "resumed" / f).read_bytes() == (tmp_path / "ref" / f).read_bytes(), f
