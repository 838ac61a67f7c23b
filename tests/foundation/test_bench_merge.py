"""`bvi.py bench --only`: the sections it keeps from BENCHMARKS.md stay under the machine details of their run."""
from bvi_cli.bench import _merge_sections

OLD = """# Benchmarks

## Machine

- date: RUN2

## bench_coupled

rows of run 2

## Sections from an earlier run

- date: RUN1

## bench_bem

rows of run 1

## bench_ros

rows of run 1
"""


def _runs_of_sections(text):
    """{section title: date of the machine block it sits under}."""
    date, out = None, {}
    for line in text.split("\n"):
        if line.startswith("- date: "):
            date = line[len("- date: "):]
        elif line.startswith("## ") and line[3:] not in ("Machine", "Sections from an earlier run"):
            out[line[3:]] = date
    return out


def _merge(tmp_path, replaced):
    path = tmp_path / "BENCHMARKS.md"
    path.write_text(OLD)
    new = ["# Benchmarks", "", "## Machine", "", "- date: RUN3"] + [x for r in replaced for x in ("", f"## {r}", "", "new")]
    return "\n".join(_merge_sections(path, new, set(replaced)))


def test_sections_of_an_earlier_run_keep_its_machine(tmp_path):
    assert _runs_of_sections(_merge(tmp_path, ["bench_coupled"])) == {
        "bench_coupled": "RUN3", "bench_bem": "RUN1", "bench_ros": "RUN1"}


def test_sections_of_two_earlier_runs_keep_theirs(tmp_path):
    text = _merge(tmp_path, ["bench_bem"])
    assert _runs_of_sections(text) == {"bench_bem": "RUN3", "bench_coupled": "RUN2", "bench_ros": "RUN1"}
    assert "rows of run 2" in text and "rows of run 1" in text


def test_no_old_file_keeps_the_new_lines(tmp_path):
    new = ["# Benchmarks", "## Machine", "- date: RUN3"]
    assert _merge_sections(tmp_path / "missing.md", list(new), {"bench_bem"}) == new
