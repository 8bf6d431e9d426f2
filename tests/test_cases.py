"""Studies made of cases: a record per case while a study runs, one pack once it is done."""

import json
import time

import pytest

import fdem
from studies.cases import done_cases, pack_cases, packed, read_cases, run_cases


def _square(item):
    return {"value": item * item}


def test_a_packed_study_resumes_from_its_pack_and_runs_only_what_is_new(tmp_path):
    folder = tmp_path / "cases"
    assert run_cases(folder, [("a", 2), ("b", 3)], _square, workers=0) == 2
    pack = pack_cases(folder)
    assert pack == packed(folder) == tmp_path / "cases.jsonl" and not folder.exists()
    assert done_cases(folder) == {"a", "b"}
    # a case of the pack is not run again; a new one is, into a file beside the pack
    assert run_cases(folder, [("a", 5), ("b", 5), ("c", 4)], _square, workers=0) == 1
    assert read_cases(folder) == [{"value": 4}, {"value": 9}, {"value": 16}]
    assert read_cases(folder, ["c"]) == [{"value": 16}]
    # packing again takes the new file in and is idempotent
    pack_cases(folder)
    text = pack.read_text()
    pack_cases(folder)
    assert pack.read_text() == text
    assert [json.loads(line)["name"] for line in text.splitlines()] == ["a", "b", "c"]


def test_a_file_overrides_the_line_of_its_name(tmp_path):
    folder = tmp_path / "cases"
    run_cases(folder, [("a", 2)], _square, workers=0)
    pack_cases(folder)
    folder.mkdir()
    (folder / "a.json").write_text(json.dumps({"value": -1}))
    assert read_cases(folder) == [{"value": -1}]


def test_a_damaged_pack_is_named_with_its_line(tmp_path):
    folder = tmp_path / "cases"
    packed(folder).write_text('{"name": "a", "record": {}}\n{"name": "b", "rec\n')
    with pytest.raises(fdem.DamagedFileError, match=r"cases\.jsonl: line 2"):
        read_cases(folder)


def _fails_on_text(item):
    if isinstance(item, str):
        raise TypeError(f"no square of {item!r}")
    return {"value": item * item}


def test_a_failing_case_stops_the_study_and_its_workers(tmp_path):
    """A task that raises in a worker stops the study with its error; the worker
    processes do not outlive it, and the cases recorded so far are kept."""
    import multiprocessing

    folder = tmp_path / "cases"
    with pytest.raises(TypeError, match="no square of 'x'"):
        run_cases(folder, [("a", 2), ("b", "x"), ("c", 3), ("d", 4)], _fails_on_text,
                  workers=2)
    # terminated, the workers are gone within moments (active_children reaps them)
    deadline = time.monotonic() + 10.0
    while multiprocessing.active_children() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not multiprocessing.active_children()
    assert set(done_cases(folder)) <= {"a", "c", "d"}
    assert all(record["value"] in (4, 9, 16) for record in read_cases(folder))


class _Slots:
    """A backend that runs a task only when waited on, one per wait, and logs what the
    loop does: how many tasks were outstanding at each submit, and each close."""

    premesh = False
    ahead = 2

    def __init__(self):
        self.pending, self.outstanding, self.closed = [], [], []

    def submit(self, function, task):
        import concurrent.futures

        future = concurrent.futures.Future()
        self.pending.append((future, function, task))
        self.outstanding.append(len(self.pending))
        return future

    def wait(self, futures):
        future, function, task = self.pending.pop(0)
        future.set_result(function(task))
        return {future}

    def close(self, futures=()):
        self.closed.append(len(futures))


def test_drive_keeps_ahead_submitted_reads_lazily_and_stops_what_runs_on_an_error():
    from studies.backends import drive

    read = []

    def tasks(n):
        for k in range(n):
            read.append(k)
            yield k, _square, k

    backend, done = _Slots(), []
    drive(backend, tasks(5), lambda key, future: done.append((key, future.result())))
    assert done == [(k, {"value": k * k}) for k in range(5)]
    assert max(backend.outstanding) == 2 and backend.closed == [0]
    # a failing record: the one task still submitted is stopped, nothing more is read
    backend, read[:] = _Slots(), []

    def fail(key, future):
        if key == 1:
            raise RuntimeError("record failed")

    with pytest.raises(RuntimeError, match="record failed"):
        drive(backend, tasks(5), fail)
    assert backend.closed == [1] and read == [0, 1, 2]
