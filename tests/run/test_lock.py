"""One writer per output (lpsph.run.lock): a run holds <out>.lock for its life; a second run
on the same output, or a --resume of a run still going, is refused in one line (exit 2) and
touches none of the first run's files; a stale lock file is taken over; the final rename does
not replace a file that appeared while the run went."""

import os
import socket

import pytest
from lpsph.cli.main import main

from lpsph.run.lock import Lock, Locked, lock_path

RUN = ["run", "dam_break_2d", "--resolution", "0.25", "--t-end", "0.002"]


def run_main(argv, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    return e.value.code, capsys.readouterr().err


def one_line(err):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("Error:") and "Traceback" not in err
    return lines[0]


def test_a_lock_refuses_a_second_holder_and_names_the_first(tmp_path):
    target = tmp_path / "r.nc"
    with Lock(target) as held:
        assert held.path == lock_path(target) and held.path.exists()
        assert held.path.read_text().split() == [str(os.getpid()), socket.gethostname()]
        with pytest.raises(Locked, match=rf"is being written by PID {os.getpid()} on "
                                         rf"{socket.gethostname()} \(lock .*r\.nc\.lock\)"):
            Lock(target).acquire()
    assert not lock_path(target).exists()  # released: removed
    with Lock(target):  # and free again
        pass


def test_a_second_run_on_the_same_output_touches_nothing_of_the_first(tmp_path, capsys):
    out = tmp_path / "same.nc"
    snaps_tmp = tmp_path / "same.snapshots.nc.tmp"
    snaps_tmp.write_bytes(b"the first run's frames")
    with Lock(out):  # the first run, still going
        code, err = run_main(RUN + ["--snapshot-every", "0.001", "--out", str(out)], capsys)
        assert code == 2
        line = one_line(err)
        assert f"is being written by PID {os.getpid()} on {socket.gethostname()}" in line
        assert "same.nc.lock" in line
        assert snaps_tmp.read_bytes() == b"the first run's frames"
        assert sorted(p.name for p in tmp_path.iterdir()) == ["same.nc.lock",
                                                             "same.snapshots.nc.tmp"]


def test_resume_while_the_run_is_still_going_is_refused(tmp_path, capsys):
    out = tmp_path / "r.nc"
    ck = tmp_path / "r.checkpoint.npz"
    ck.write_bytes(b"the running run's checkpoint")
    with Lock(out):
        code, err = run_main(RUN + ["--resume", "--out", str(out)], capsys)
    assert code == 2 and "is being written by PID" in one_line(err)
    assert ck.read_bytes() == b"the running run's checkpoint"


def test_a_stale_lock_file_is_taken_over(tmp_path, capsys):
    out = tmp_path / "r.nc"
    lock_path(out).write_text("999999 a-host-long-gone\n")  # its flock is free
    main_rc = None
    try:
        main(RUN + ["--out", str(out)])
    except SystemExit as e:
        main_rc = e.code
    assert main_rc in (None, 0) and out.exists()
    assert not lock_path(out).exists()


def test_the_final_write_does_not_replace_a_file_that_appeared(tmp_path, capsys, monkeypatch):
    """Without --overwrite, an output that appeared after the start (another writer that
    took no lock) is not replaced: exit 4, the file as it was, no temporary file."""
    import lpsph.run.simulate as sim

    out = tmp_path / "r.nc"
    orig = sim.StepLoop.run_to_end

    def meanwhile(self, *a, **k):
        out.write_bytes(b"written meanwhile")
        return orig(self, *a, **k)

    monkeypatch.setattr(sim.StepLoop, "run_to_end", meanwhile)
    code, err = run_main(RUN + ["--out", str(out)], capsys)
    assert code == 4 and "appeared while the run went" in one_line(err)
    assert out.read_bytes() == b"written meanwhile"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.nc"]
    try:
        main(RUN + ["--out", str(out), "--overwrite"])
    except SystemExit as e:
        assert e.code in (None, 0)
    assert out.read_bytes() != b"written meanwhile"
