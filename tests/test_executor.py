"""core.executor: the one executor of the studies (sweep, assess, batch, bench), on local processes and on Dask.

submit / as_completed / map give results in the order the callers need; cancel and a `with` block left by an
exception stop within parallel.STOP_TIMEOUT_S and leave no worker alive; close waits for the work; Ctrl-C
(SIGINT to the process group, as a terminal sends it) ends a program that uses it with 130, no process left
and only whole lines in the file it appends results to; Dask's optional import fails with a clear error.
"""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from vphri_mj.core import executor as E
from vphri_mj.core.errors import ConfigError
from vphri_mj.core.parallel import STOP_TIMEOUT_S


def _sleep_and_return(args):
    seconds, value = args
    time.sleep(seconds)
    return value


def _pid(_=None):
    return os.getpid()


def _fail(_):
    raise ValueError("a failed item")


def _sigint_ignored(_=None):
    return signal.getsignal(signal.SIGINT) == signal.SIG_IGN


_INIT = {}


def _init(value):
    _INIT["value"] = value


def _read_init(_=None):
    return _INIT.get("value")


def test_as_completed_yields_in_finishing_order_and_ties_in_submission_order():
    with E.local(2) as ex:
        ex.start()
        slow, fast = ex.submit(_sleep_and_return, (1.0, "slow")), ex.submit(_sleep_and_return, (0.05, "fast"))
        assert [f.result() for f in ex.as_completed([slow, fast])] == ["fast", "slow"]
        # all finished before the call: the order given, whatever order they finished in
        futures = [ex.submit(_sleep_and_return, (0.3 - 0.1 * k, k)) for k in range(3)]
        while not all(f.done() for f in futures):
            time.sleep(0.01)
        assert [f.result() for f in ex.as_completed(futures)] == [0, 1, 2]
        assert [f.result() for f in ex.as_completed(futures[::-1])] == [2, 1, 0]


def test_map_returns_results_in_the_items_order_and_reports_each():
    done = []
    with E.local(2) as ex:
        got = ex.map(_sleep_and_return, [(0.4, "a"), (0.0, "b"), (0.2, "c")], on_done=lambda i, r: done.append((i, r)))
    assert got == ["a", "b", "c"]
    assert sorted(done) == [(0, "a"), (1, "b"), (2, "c")] and done[0] == (1, "b")  # as they finished


def test_workers_ignore_sigint_and_run_their_initialiser():
    with E.local(2, initializer=_init, initargs=("set",)) as ex:
        ex.start()
        assert all(ex.map(_sigint_ignored, range(4)))  # Ctrl-C is the parent's business
        assert ex.map(_read_init, range(2)) == ["set", "set"]


def test_start_forks_every_worker_at_once():
    with E.local(2) as ex:
        ex.start()
        assert len(ex.pool._processes) == 2 and all(p.is_alive() for p in ex.pool._processes.values())


def test_an_item_s_exception_comes_back_with_its_result():
    with E.local(2) as ex:
        fut = ex.submit(_fail, 0)
        (done,) = ex.as_completed([fut])
        assert not ex.finished(done)
        with pytest.raises(ValueError, match="a failed item"):
            done.result()
        pending = ex.submit(_sleep_and_return, (1.0, "later"))
        assert not ex.finished(pending)  # not yet
        (ok,) = ex.as_completed([pending])
        assert ex.finished(ok) and ok.result() == "later"


def test_cancel_drops_the_queue_and_ends_the_workers_within_the_bound():
    ex = E.local(2)
    ex.start()
    processes = list(ex.pool._processes.values())
    futures = [ex.submit(_sleep_and_return, (0.5, k)) for k in range(20)]  # 5 s of work on two workers
    time.sleep(0.2)
    t0 = time.monotonic()
    ex.cancel()
    assert time.monotonic() - t0 < STOP_TIMEOUT_S
    # two were running and at most a few queued for the workers: the others are cancelled, none finishes later
    assert sum(f.cancelled() for f in futures) >= 20 - 2 - 3
    assert not any(p.is_alive() for p in processes)
    ex.close()  # after cancel: nothing more to do, no error


def test_close_waits_for_the_work_submitted():
    ex = E.local(2)
    futures = [ex.submit(_sleep_and_return, (0.2, k)) for k in range(4)]
    ex.close()
    assert [f.result(timeout=0) for f in futures] == [0, 1, 2, 3]


def test_leaving_the_block_by_an_exception_does_not_wait_for_the_queue():
    t0 = time.monotonic()
    with pytest.raises(RuntimeError, match="stop"):
        with E.local(2) as ex:
            futures = [ex.submit(_sleep_and_return, (0.5, k)) for k in range(20)]
            raise RuntimeError("stop")
    assert time.monotonic() - t0 < STOP_TIMEOUT_S  # not the 5 s of queued work
    assert sum(f.cancelled() for f in futures) >= 20 - 2 - 3


def test_as_completed_raises_keyboardinterrupt_when_its_stop_says_so():
    with E.local(1) as ex:
        fut = ex.submit(_sleep_and_return, (30.0, "never"))
        t0 = time.monotonic()
        calls = []
        with pytest.raises(KeyboardInterrupt):
            for _ in ex.as_completed([fut], stop=lambda: calls.append(1) or len(calls) > 2, poll=0.05):
                pass
        assert time.monotonic() - t0 < 2.0 and not fut.done()  # within a few polls, not after the 30 s item
        ex.cancel()


# --- Ctrl-C ----------------------------------------------------------------------------------------

#: A program as the studies use the executor: it appends each result to a file as it comes (held: a line is
#: written whole) and ends with 130 on Ctrl-C, as the CLI does.
PROGRAM = textwrap.dedent("""\
    import os, sys, time
    from vphri_mj.core.executor import local
    from vphri_mj.core.parallel import hold_sigint

    def item(k):
        time.sleep(0.25)
        return f"{k:04d} " + "x" * 2000 + " end"

    out = sys.argv[1]
    try:
        with open(out, "a") as f, local(2) as ex, hold_sigint(deliver=False) as held:
            futures = [ex.submit(item, k) for k in range(400)]  # 50 s of work on two workers
            print("started", flush=True)
            for fut in ex.as_completed(futures, stop=lambda: held.received):
                f.write(fut.result() + "\\n")
                f.flush()
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        sys.stdout.flush()
        os._exit(130)
    """)


def _group_members(pgid: int) -> list[str]:
    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        if int(fields[2]) == pgid and fields[0] != "Z":
            out.append(f"{entry} {fields[0]}")
    return out


# a fresh Python process (the package imported anew, about 1-3 s of CPU): the slow tier, like other subprocess runs
@pytest.mark.slow
@pytest.mark.skipif(sys.platform != "linux" or not Path("/proc/self/stat").exists(), reason="process groups, /proc")
def test_ctrl_c_ends_at_once_with_130_no_process_left_and_only_whole_lines(tmp_path):
    program, out = tmp_path / "program.py", tmp_path / "results.txt"
    program.write_text(PROGRAM)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)  # the child must not inherit SIG_IGN
    try:
        proc = subprocess.Popen([sys.executable, str(program), str(out)], start_new_session=True,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert proc.stdout.readline().strip() == "started"
    deadline = time.monotonic() + 120  # until some results are written: the interruption lands mid-run
    while time.monotonic() < deadline and (not out.exists() or out.read_text().count("\n") < 3):
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGINT)
    t0 = time.monotonic()
    try:
        stdout, stderr = proc.communicate(timeout=STOP_TIMEOUT_S + 10)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        pytest.fail("no exit after Ctrl-C")
    took = time.monotonic() - t0
    left = _group_members(proc.pid)
    if left:
        os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130 and "interrupted" in stdout and not stderr, (proc.returncode, stdout, stderr)
    assert not left, left
    assert took < STOP_TIMEOUT_S + 3.0  # not the 50 s of queued work
    lines = out.read_text().split("\n")
    assert lines[-1] == ""  # ends with a whole line
    assert 3 <= len(lines) - 1 < 400 and all(len(x) == 2009 and x.endswith(" end") for x in lines[:-1])


# --- Dask ---------------------------------------------------------------------------------------------

def test_dask_s_missing_extra_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # `import distributed` raises ImportError
    with pytest.raises(ConfigError, match=r"--scheduler needs dask.distributed: pip install 'vphri_mj\[dask\]'"):
        E.dask("tcp://127.0.0.1:1")


def test_an_unreachable_scheduler_is_a_clear_error():
    pytest.importorskip("distributed")
    with pytest.raises(ConfigError, match=r"--scheduler: cannot reach a Dask scheduler at 'tcp://127.0.0.1:9'"):
        E.dask("tcp://127.0.0.1:9")


def test_the_same_interface_on_dask():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        with E.open_executor(scheduler=cluster.scheduler_address) as ex:
            assert isinstance(ex, E.DaskExecutor)
            slow, fast = ex.submit(_sleep_and_return, (1.0, "slow")), ex.submit(_sleep_and_return, (0.05, "fast"))
            assert [f.result() for f in ex.as_completed([slow, fast])] == ["fast", "slow"]
            assert ex.finished(slow) and ex.map(_sleep_and_return, [(0.3, "a"), (0.0, "b")]) == ["a", "b"]
            queued = [ex.submit(_sleep_and_return, (5.0, k)) for k in range(6)]
            t0 = time.monotonic()
            ex.cancel()
            assert time.monotonic() - t0 < E.CLOSE_TIMEOUT_S + 1.0
            assert not any(ex.finished(f) for f in queued)
        # the cluster is unharmed: it still runs work after the cancelled client left
        with distributed.Client(cluster) as client:
            assert client.submit(sum, [1, 2], pure=False).result(timeout=30) == 3
