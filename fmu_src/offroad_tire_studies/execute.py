"""Run a study's tasks on Dask, resumably: every finished task is saved at once in the study folder.

- Cluster: a LocalCluster on this machine (one single-threaded worker process per core, so the FMU and numpy do
  not share a worker) or an existing scheduler (``tcp://HOST:PORT``). Dask schedules; nothing here does.
- Resume: a study folder holds ``study.json`` (what the study is) and ``parts/<key>.pkl`` (one per finished
  task, written atomically by the client as the result arrives). Started again, only the missing keys are
  submitted; a folder holding a different study is refused rather than mixed.
- Lost workers: Dask reschedules the tasks of a worker that dies. The LocalCluster's scheduler is told to retry
  a task once (``distributed.scheduler.allowed-failures = 1``); after that Dask raises KilledWorker, and the
  task's points are reported failed with that reason. Results already saved are never lost. On an existing
  cluster the retry count is that scheduler's setting (docs/studies.md says how to set it).
"""

from __future__ import annotations

import json
import os
import pickle
import uuid
from collections.abc import Callable
from pathlib import Path

import dask
from distributed import Client, LocalCluster, as_completed
from tqdm import tqdm

ALLOWED_FAILURES = 1  # retries of a task whose worker died, before its points are reported failed


class StudyError(RuntimeError):
    """A problem the user can fix (a folder holding another study, a scheduler that cannot be reached)."""


def check_scheduler(address: str) -> str:
    """``tcp://HOST:PORT`` with a port in 1..65535, else a clear error."""
    host_port = address[len("tcp://"):] if address.startswith("tcp://") else None
    host, _, port = (host_port or "").rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise StudyError(f"--scheduler {address!r}: expected tcp://HOST:PORT (e.g. tcp://127.0.0.1:8786)")
    return address


def open_client(scheduler: str | None = None, workers: int | None = None) -> Client:
    """A client of an existing scheduler, or of a new LocalCluster with ``workers`` processes (default: cores)."""
    if scheduler:
        try:
            client = Client(check_scheduler(scheduler), timeout="10s")
        except OSError as exc:
            raise StudyError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        try:
            client.wait_for_workers(1, timeout=60)
        except TimeoutError:
            client.close()
            raise StudyError(f"--scheduler {scheduler}: no worker joined within 60 s (start some with "
                             f"`dask worker {scheduler}`)") from None
        return client
    n = workers or os.cpu_count() or 1
    with dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=":0")  # a free port: no clash warning beside another cluster
    return Client(cluster)


def close_client(client: Client) -> None:
    cluster = client.cluster
    client.close()
    if cluster is not None:
        cluster.close()


class StudyFolder:
    """``study.json`` and the saved results of finished tasks in one output folder."""

    def __init__(self, folder: Path | str, spec: dict, *, fresh: bool = False):
        self.folder = Path(folder)
        self.parts = self.folder / "parts"
        self.parts.mkdir(parents=True, exist_ok=True)
        path = self.folder / "study.json"
        text = json.dumps(spec, indent=2, sort_keys=True)
        if path.exists() and not fresh:
            if json.loads(path.read_text()) != json.loads(text):
                raise StudyError(f"{self.folder} holds a different study (study.json differs): give another "
                                 "--out, or --fresh to discard its saved results")
        else:
            for old in self.parts.glob("*.pkl"):
                old.unlink()
            path.write_text(text + "\n")

    def done(self) -> set[str]:
        return {p.stem for p in self.parts.glob("*.pkl")}

    def save(self, key: str, result) -> None:
        tmp = self.parts / f".{key}.tmp"
        tmp.write_bytes(pickle.dumps(result))
        os.replace(tmp, self.parts / f"{key}.pkl")  # atomic: a killed study never leaves half a part

    def load(self, key: str):
        return pickle.loads((self.parts / f"{key}.pkl").read_bytes())


def run_tasks(client: Client | None, function: Callable, tasks: dict[str, tuple], folder: StudyFolder, *,
              failed: Callable[[tuple, str], object], label: str,
              on_saved: Callable | None = None) -> tuple[dict, dict]:
    """``function(*tasks[key])`` for every key not yet in ``folder``: (key -> result for all keys, counts).

    ``client`` None runs in this process (the serial reference). ``failed(args, reason)`` makes the result of a
    task Dask gave up on; it is reported but not saved, so a resumed study tries those points again.
    ``on_saved(key, counts)`` is called after each finished task (progress hooks, tests).
    """
    saved = folder.done()
    todo = {k: v for k, v in tasks.items() if k not in saved}
    counts = {"total": len(tasks), "reused": len(tasks) - len(todo), "computed": 0, "failed": 0}
    results = {}
    run = uuid.uuid4().hex[:8]  # task keys unique per run: a long-lived cluster never confuses two studies
    bar = tqdm(total=len(tasks), initial=counts["reused"], desc=label, unit="task", disable=None)
    try:
        if client is None:
            for key, args in todo.items():
                results[key] = function(*args)
                _keep(folder, key, results[key], counts, bar, on_saved)
        else:
            futures = {client.submit(function, *args, key=f"{label}-{key}-{run}", pure=False): key
                       for key, args in todo.items()}
            for future in as_completed(futures):
                key = futures[future]
                try:
                    results[key] = future.result()
                except Exception as exc:  # KilledWorker after the retry, or a bug in a task
                    results[key] = failed(todo[key], f"{type(exc).__name__}: {exc}")
                    counts["failed"] += 1
                    bar.update(1)
                else:
                    _keep(folder, key, results[key], counts, bar, on_saved)
                future.release()
    finally:
        bar.close()
    return {key: results[key] if key in results else folder.load(key) for key in tasks}, counts


def _keep(folder, key, result, counts, bar, on_saved) -> None:
    folder.save(key, result)
    counts["computed"] += 1
    bar.update(1)
    if on_saved is not None:
        on_saved(key, counts)
