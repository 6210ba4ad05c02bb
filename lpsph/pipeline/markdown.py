"""The markdown of the published page (``lpsph.pipeline.publish``): a table cell, a row split
into its cells, a table from rows, the first table of a text as a DataFrame, counts of
distinct values as text, and ``Page``, the page being assembled (its lines, the CSVs beside
it and its figures' PNGs)."""

from __future__ import annotations

import io
import re
from dataclasses import dataclass, field

import pandas as pd

from lpsph import LpsphError
from lpsph.pipeline.tables import to_markdown


def cell(v) -> str:
    """A markdown table cell: pipes escaped, line breaks as spaces."""
    return str(v).replace("|", "\\|").replace("\n", " ")


def split_row(line: str) -> list[str]:
    """The cells of one markdown table row (escaped pipes stay inside their cell)."""
    inner = line.strip()[1:-1] if line.strip().startswith("|") else line.strip()
    return [c.strip() for c in re.split(r"(?<!\\)\|", inner)]


def markdown_table(rows: list[list], head: list[str]) -> list[str]:
    """A markdown table: the head, the rule, a line per row (cells escaped)."""
    return (["| " + " | ".join(cell(h) for h in head) + " |", "|" + "---|" * len(head)]
            + ["| " + " | ".join(cell(c) for c in r) + " |" for r in rows])


def count_runs(values) -> str:
    """'a (3 runs), b (1 run)' for the distinct values, most frequent first."""
    n: dict[str, int] = {}
    for v in values:
        n[v] = n.get(v, 0) + 1
    return ", ".join(f"{k} ({c} run{'s' if c != 1 else ''})"
                     for k, c in sorted(n.items(), key=lambda kv: (-kv[1], kv[0])))


def count_statuses(values) -> str:
    """'10 complete, 2 diverged' (the most frequent first)."""
    n: dict[str, int] = {}
    for v in values:
        n[v] = n.get(v, 0) + 1
    return ", ".join(f"{c} {k}" for k, c in sorted(n.items(), key=lambda kv: (-kv[1], kv[0])))


def markdown_to_frame(text: str) -> pd.DataFrame | None:
    """The first markdown table of text as a DataFrame of strings (None: no table)."""
    lines = text.splitlines()
    for i, ln in enumerate(lines[:-1]):
        if ln.startswith("|") and re.fullmatch(r"\|(\s*:?-+:?\s*\|)+", lines[i + 1].strip()):
            head = split_row(ln)
            rows = []
            for row in lines[i + 2:]:
                if not row.startswith("|"):
                    break
                rows.append(split_row(row))
            return pd.DataFrame(rows, columns=head, dtype=str)
    return None


@dataclass
class Page:
    """The page being assembled: its lines, the CSVs beside it, its figures' PNGs, the pages
    beside it (NAME.md: the appendices of an article) and the size limit of one figure
    (figure_limit [B]; None: figure_files.MAX_FIGURE_BYTES)."""

    lines: list = field(default_factory=list)
    csvs: dict = field(default_factory=dict)  # name -> text
    pngs: dict = field(default_factory=dict)  # name -> bytes
    figure_limit: int | None = None
    pages: dict = field(default_factory=dict)  # name -> text of NAME.md

    def take(self, name: str, other: Page) -> None:
        """other's lines as the page NAME.md beside this one, its CSVs and PNGs as this
        page's (a name taken twice is a bug, said plainly)."""
        for mine, theirs, what in ((self.csvs, other.csvs, "table"),
                                   (self.pngs, other.pngs, "figure")):
            both = sorted(set(mine) & set(theirs))
            if both:
                raise LpsphError(f"two {what}s named {both[0]} on the page")
            mine.update(theirs)
        self.pages[name] = "\n".join(other.lines).rstrip("\n") + "\n"

    def add(self, *lines: str) -> None:
        self.lines.extend(lines)

    def table(self, name: str, df: pd.DataFrame, notes: list[str]) -> None:
        """The DataFrame on the page (tables.to_markdown) and as NAME.csv beside it."""
        self.add(to_markdown(df, notes).rstrip("\n"), "", f"CSV: [{name}.csv]({name}.csv)", "")
        self.csv(name, df, notes)

    def csv(self, name: str, df: pd.DataFrame, notes: list[str]) -> None:
        if name in self.csvs:
            raise LpsphError(f"two tables named {name} on the page")  # a bug, said plainly
        buf = io.StringIO()
        buf.write("".join(f"# {n}\n" for n in notes))
        df.to_csv(buf, index=False, lineterminator="\n")
        self.csvs[name] = buf.getvalue()

    def figure(self, name: str, data: bytes, alt: str) -> None:
        self.pngs[name] = data
        self.add(f"![{alt}](figures/{name}.png)", "")


def not_run(spec: str, what: str = "") -> str:
    """What the page says where a spec without runs would have its table or figure."""
    return (f"**not run**: no runs of `experiments/{spec}.toml` in the results folder"
            + (f" ({what})" if what else "") + ".")
