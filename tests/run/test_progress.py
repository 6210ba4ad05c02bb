"""The progress display: plain lines with an ETA when stderr is not a terminal."""

from lpsph.run.progress import Progress


def test_plain_lines_off_a_terminal(capsys, monkeypatch):
    monkeypatch.setattr(Progress, "LOG_EVERY", 0.0)
    p = Progress(2.0, True)
    assert p.bar is None  # capsys's stderr is no terminal: no tqdm bar
    p.update(0.5, 10)
    p.update(2.0, 40, final=True)
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith(" 25.0% t=0.5000/2 s step 10") and "ETA" in lines[0]
    assert lines[-1].startswith("100.0% t=2.0000/2 s step 40") and lines[-1].endswith("ETA 00:00")


def test_silent_unless_asked(capsys):
    p = Progress(1.0, None)  # None: only on a terminal
    p.update(0.5, 1)
    p.update(1.0, 2, final=True)
    assert capsys.readouterr().err == ""
