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
