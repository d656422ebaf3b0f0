"""A store shared by several processes at once: each entry is computed once, a write in progress is
never called corrupted, a dead holder blocks no one, the corruption notice gets its own line above a
progress bar, and two runs started in the same second get two report folders.

The other processes are this module run as a script (``python test_store_sharing.py ROLE ARGS``).
"""

import hashlib
import logging
import os
import signal
import subprocess
import sys
import threading
import time
import types
from pathlib import Path

import numpy as np
import xarray as xr

import mspsf.mc
import mspsf.store
from mspsf.mc.tallies import TallyGrid
from mspsf.runs import run_folders, validation
from mspsf.runs.mc_batches import RunSpec, run_batches
from mspsf.runs.run_folders import claim_run_folder
from mspsf.scene import Medium, Tank
from mspsf.store import Store

BATCHES = 6
WORK_SECONDS = 0.3  # each fake batch takes this long, so two processes starting together overlap
SPEC = RunSpec(Tank(Medium(0.0003, 0.1)), BATCHES * 10, BATCHES, 3, ("slice",), None, TallyGrid())


def _batch_values(seed: int) -> xr.Dataset:
    return xr.Dataset({"v": ("x", np.arange(4.0) + seed)}, attrs={"seconds": WORK_SECONDS})


def _counting_simulate(counter: Path):
    """A stand-in for mspsf.mc.simulate that appends the batch's seed to ``counter`` per call."""

    def simulate(tank, photons, seed, **options):
        with open(counter, "a") as handle:
            handle.write(f"{seed}\n")
        time.sleep(WORK_SECONDS)
        data = _batch_values(seed)
        return types.SimpleNamespace(to_dataset=lambda: data)

    return simulate


def _computed(counter: Path) -> list[int]:
    return [int(line) for line in counter.read_text().split()] if counter.exists() else []


# ------------------------------------------------------------------------- the other processes' roles
def _role_run_batches(root: str, counter: str, go: str) -> None:
    """Wait for the file ``go``, run SPEC's batches, print a digest of the stacked values."""
    mspsf.mc.simulate = _counting_simulate(Path(counter))
    Path(f"{go}.{os.getpid()}").touch()
    while not os.path.exists(go):
        time.sleep(0.005)
    stacked = run_batches(SPEC, Store(root))
    print(hashlib.sha256(stacked["v"].values.tobytes()).hexdigest())


def _role_hold(root: str, kind: str, key: str, started: str, release: str) -> None:
    """Claim ``key`` and compute it until the file ``release`` exists (batch 0's values)."""

    def held() -> xr.Dataset:
        Path(started).touch()
        while not os.path.exists(release):
            time.sleep(0.01)
        return _batch_values(SPEC.batch_seed(0))

    Store(root).obtain(kind, key, held)


def _role_corrupted_notice(root: str) -> None:
    """simulate_all's bar over two fake batches, a corrupted entry found between them."""
    store, key = Store(root), "ef" * 32
    store.save("mc", key, xr.Dataset({"v": ("x", np.ones(64))}))
    path = store.path("mc", key)
    raw = bytearray(path.read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    path.write_bytes(bytes(raw))

    def fake_run_batches(spec, store, *, backend=None, on_batch=None):
        data = xr.Dataset(attrs={"seconds": 0.0})
        on_batch(data, True)
        assert store.load("mc", key) is None
        on_batch(data, False)
        return data

    validation._specs = lambda config: {"run": types.SimpleNamespace(batches=2)}
    validation.run_batches = fake_run_batches
    validation.simulate_all(None, store, None, progress=True)


ROLES = {"run_batches": _role_run_batches, "hold": _role_hold, "notice": _role_corrupted_notice}


def _child(role: str, *args: object) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, __file__, role, *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_for(condition, seconds: float = 60.0) -> None:
    deadline = time.monotonic() + seconds
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.02)


# ------------------------------------------------------------------------------------------- tests
def test_two_processes_at_once_compute_each_batch_once(tmp_path):
    """Two processes run the same BATCHES batches on one empty store, started together: every batch
    is computed exactly once in all, both stack identical results, neither reports corruption."""
    counter, go = tmp_path / "computed.txt", tmp_path / "go"
    children = [_child("run_batches", tmp_path / "store", counter, go) for _ in range(2)]
    _wait_for(lambda: len(list(tmp_path.glob("go.*"))) == 2)
    go.touch()
    outputs = [child.communicate(timeout=120) for child in children]
    for child, (_, stderr) in zip(children, outputs, strict=True):
        assert child.returncode == 0, stderr
        assert "corrupted" not in stderr
    assert sorted(_computed(counter)) == [SPEC.batch_seed(i) for i in range(BATCHES)]
    assert outputs[0][0] == outputs[1][0]


def test_batches_computed_elsewhere_are_left_to_the_end_and_loaded(tmp_path, monkeypatch):
    """While another process computes batch 0, run_batches computes batches 1..5 first, then waits for
    batch 0 and loads the other process's result instead of computing it."""
    counter, started, release = tmp_path / "computed.txt", tmp_path / "started", tmp_path / "release"
    holder = _child("hold", tmp_path / "store", "mc", SPEC.batch_key(0), started, release)
    _wait_for(started.exists)
    monkeypatch.setattr(mspsf.mc, "simulate", _counting_simulate(counter))
    flags: list[bool] = []
    result: dict = {}

    def run() -> None:
        result["stacked"] = run_batches(
            SPEC, Store(tmp_path / "store"), on_batch=lambda ds, cached: flags.append(cached)
        )

    worker = threading.Thread(target=run)
    worker.start()
    _wait_for(lambda: len(flags) == BATCHES - 1)
    time.sleep(0.3)
    assert worker.is_alive() and len(flags) == BATCHES - 1  # waiting for batch 0, not computing it
    release.touch()
    worker.join(60)
    assert holder.wait(60) == 0
    assert _computed(counter) == [SPEC.batch_seed(i) for i in range(1, BATCHES)]
    assert flags == [False] * (BATCHES - 1) + [True]
    seeds = np.array([SPEC.batch_seed(i) for i in range(BATCHES)])
    np.testing.assert_array_equal(result["stacked"]["v"].values, np.arange(4.0) + seeds[:, None])


def test_a_killed_holder_blocks_no_one(tmp_path):
    """A second caller waits while the holder computes; once the holder is killed (SIGKILL) the second
    takes over the lock file the holder left behind and computes the entry itself at once."""
    key, started = "ab" * 32, tmp_path / "started"
    holder = _child("hold", tmp_path / "store", "demo", key, started, tmp_path / "never")
    _wait_for(started.exists)
    store, calls = Store(tmp_path / "store"), []
    lock = store.path("demo", key).with_suffix(".lock")
    holders_file = os.stat(lock).st_ino

    def compute() -> xr.Dataset:
        calls.append(os.stat(lock).st_ino)
        return xr.Dataset({"v": ("x", [1.0])})

    worker = threading.Thread(target=lambda: store.obtain("demo", key, compute))
    worker.start()
    worker.join(1.0)
    assert worker.is_alive() and not calls  # waits for the holder instead of computing
    holder.send_signal(signal.SIGKILL)
    worker.join(30)
    assert holder.wait(10) == -signal.SIGKILL
    assert not worker.is_alive() and calls == [holders_file]  # computed once, under the file left behind
    assert store.has("demo", key) and not store.busy("demo", key)
    assert not lock.exists()


def test_an_entry_half_written_elsewhere_is_waited_for_not_called_corrupted(tmp_path, monkeypatch, caplog):
    """A load that comes while a writer has renamed its data into place but not yet its checksum
    sidecar waits for the sidecar and returns the data: no corruption notice, nothing removed."""
    store, key = Store(tmp_path / "store"), "cd" * 32
    data_written, go_on = threading.Event(), threading.Event()
    write = mspsf.store._write_atomically

    def slow_sidecar(path, writer):
        if path.suffix == ".json":
            data_written.set()
            go_on.wait(30)
        write(path, writer)

    monkeypatch.setattr(mspsf.store, "_write_atomically", slow_sidecar)
    writer = threading.Thread(target=lambda: store.save("demo", key, xr.Dataset({"v": ("x", [7.0])})))
    writer.start()
    assert data_written.wait(30)
    loaded: dict = {}
    reader = threading.Thread(target=lambda: loaded.update(ds=store.load("demo", key)))
    with caplog.at_level(logging.WARNING, logger="mspsf.store"):
        reader.start()
        reader.join(0.5)
        go_on.set()
        writer.join(30)
        reader.join(30)
    assert "corrupted" not in caplog.text
    assert loaded["ds"] is not None and float(loaded["ds"].v[0]) == 7.0
    assert store.has("demo", key)


def test_corruption_notice_prints_on_its_own_line_above_the_progress_bar(tmp_path):
    """simulate_all's bar is on stderr; a corrupted entry found meanwhile is announced on a line of its
    own (the bar cleared first), not glued to the bar's text."""
    child = _child("notice", tmp_path / "store")
    _, stderr = child.communicate(timeout=120)
    assert child.returncode == 0, stderr
    at = stderr.index("store entry mc/")
    assert "Monte Carlo batches" in stderr[:at]  # the bar was drawn before
    assert stderr[at - 1] in "\r\n"
    assert stderr[at:].split("\n")[0].endswith("it will be recomputed")


def test_run_folders_claimed_in_the_same_second_differ(tmp_path, monkeypatch):
    """Eight runs with the same settings key claiming folders at once, in one second (the clock is
    frozen), get eight different folders."""
    monkeypatch.setattr(run_folders.time, "strftime", lambda fmt: "20261220-120000")
    folders: list[Path] = []
    threads = [
        threading.Thread(target=lambda: folders.append(claim_run_folder(tmp_path / "reports", "441a6f3a")))
        for _ in range(8)
    ]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    names = {folder.name for folder in folders}
    assert len(names) == 8 and all(folder.is_dir() for folder in folders)
    assert {"20261220-120000-441a6f3a", "20261220-120000-441a6f3a-8"} <= names


if __name__ == "__main__":
    ROLES[sys.argv[1]](*sys.argv[2:])
