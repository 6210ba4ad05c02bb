"""lpsph.run.provenance: the commit and machine a result names, and record names that never
replace an earlier record."""

import re

from lpsph.run.provenance import new_record_path, source_commit


def test_a_second_record_of_one_commit_and_day_gets_a_name_of_its_own(tmp_path):
    first = new_record_path(tmp_path, "time_to_solution", ".csv")
    assert re.fullmatch(r"time_to_solution-\d{4}-\d{2}-\d{2}-" + re.escape(source_commit())
                        + r"\.csv", first.name)
    first.write_text("one")
    second = new_record_path(tmp_path, "time_to_solution", ".csv")
    assert second.name == first.name.replace(".csv", "-2.csv")
    second.write_text("two")
    assert new_record_path(tmp_path, "time_to_solution", ".csv").name == \
        first.name.replace(".csv", "-3.csv")
    assert first.read_text() == "one"  # nothing replaced


def test_a_record_csv_keeps_its_header_and_rows_and_leaves_no_temporary_file(tmp_path):
    from lpsph.run.provenance import read_record_csv, write_record_csv

    path = write_record_csv(tmp_path / "r.csv", {"commit": "abc", "lpsph": {"eta": 0.01}},
                            ("a", "b"), [{"a": 1, "b": 2, "extra": 3}, {"a": 4}])
    lines = path.read_text().splitlines()
    assert lines[:2] == ["# commit: abc", '# lpsph: {"eta": 0.01}'] and lines[2] == "a,b"
    assert read_record_csv(path) == [{"a": "1", "b": "2"}, {"a": "4", "b": ""}]
    assert not list(tmp_path.glob("*.tmp"))
