"""The reproduction's prose comes from its templates, filled from the computed numbers."""

import csv
import json
import re
from pathlib import Path

import pytest

from prescribed.reproduction import keeps_claim, large_angles, tradeoff
from prescribed.reproduction.report import _sentence, render_markdown
from prescribed.reproduction.templates import _lines, fill, line

DOCS = Path(__file__).resolve().parents[2] / "docs" / "reproduction"
LARGE_ANGLES = DOCS.parent / "large-angles"


def _large_angle_records(path):
    """The study's records as ``large_angles.csv`` holds them (an empty cell is None)."""
    labels = {"plant", "set", "reading", "controller"}
    with path.open(encoding="utf-8", newline="") as stream:
        rows = list(csv.DictReader(stream))
    return [
        {
            key: value
            if key in labels
            else int(value)
            if key == "runs"
            else None
            if value == ""
            else float(value)
            for key, value in row.items()
        }
        for row in rows
    ]


def test_the_published_report_is_what_the_templates_render_from_its_numbers():
    summary = json.loads((DOCS / "summary.json").read_text(encoding="utf-8"))
    assert render_markdown(summary) == (DOCS / "summary.md").read_text(encoding="utf-8")
    tol = summary["tolerance"]
    assert {r["case"]: _sentence(r, tol) for r in summary["main"]} == summary["sentences"]


def test_the_published_tradeoff_page_is_what_the_templates_render_from_its_records():
    folder = DOCS / "tradeoff"
    records = json.loads((folder / "tradeoff.json").read_text(encoding="utf-8"))
    page = tradeoff.render(records)
    assert page == (folder / "tradeoff.md").read_text(encoding="utf-8")
    assert all(f"({name})" in page and (folder / name).is_file() for name in tradeoff.FIGURES)


def test_the_published_large_angles_page_is_what_the_templates_render_from_its_csv():
    records = _large_angle_records(LARGE_ANGLES / "large_angles.csv")
    runs = {rec["runs"] for rec in records}
    assert len(runs) == 1  # every set has the same number of initial states
    figures = large_angles.figure_names()
    page = large_angles.render(records, runs.pop(), figures)
    assert page == (LARGE_ANGLES / "large_angles.md").read_text(encoding="utf-8")
    assert all((LARGE_ANGLES / f"{name}.png").is_file() for name in figures)


def test_a_large_angle_finding_with_nothing_to_name_says_so():
    quiet = [
        {**rec, "converged": 0.0, "gimbal_lock": 0.0, "law_singular": 0.0}
        for rec in _large_angle_records(LARGE_ANGLES / "large_angles.csv")
    ]
    found = large_angles.findings(quiet)
    assert len(found) == len(large_angles.SETS) * len(large_angles.READINGS)
    for finding in found:
        assert finding.count(": none") == 2 and finding.endswith("converged by ts for no law.")


def test_without_the_tradeoff_the_section_says_so_in_its_place():
    section = json.loads((DOCS / "summary.json").read_text(encoding="utf-8"))["keeps_claim"]
    full = keeps_claim.render(section)
    short = keeps_claim.render({**section, "tradeoff": None})
    start, end = full.index("### What prescribed time"), full.index("- Figs. 2-7 with pt-observer")
    skipped = line("keeps_claim", "tradeoff_skipped")
    assert short == full[:start] + skipped + "\n\n" + full[end:]
    assert "$" not in short and "tradeoff/" not in short


def test_a_missing_value_is_named_and_no_placeholder_is_left():
    with pytest.raises(KeyError, match="solver"):
        line("section", "adaptive")
    filled = line("verdict", "staying", holds="holds", steady="1e-3")
    assert "$" not in filled and filled.endswith("= 1e-3 rad).")
    with pytest.raises(KeyError):
        fill("summary.md")


def test_every_line_template_names_only_simple_placeholders():
    for table in _lines().values():
        for text in table.values():
            assert re.findall(r"\$(?![A-Za-z_{])", text) == [], text
