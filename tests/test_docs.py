"""The docs follow the code and their own rules.

The code: every node's parameter table in the docs is the node's own table (``tools/docs_tables``),
the topic table lists every topic of ``manipulator_sim.topics``, and the ``ros2 run`` commands name
executables that exist. The rules: the README is short and says up front what the system is, how
to run it and what it found; the README and the reference pages carry no commit hashes, no history
of how the work went, no dates or clock times and no paths of one machine; every relative link
leads to a file; ``docs/README.md`` lists every page and record; every record in
``docs/benchmarks/`` names its command, machine and date. Each rule is a function that returns
what breaks it, and each function is shown to find a bad sample.
"""
import importlib.machinery
import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
README = ROOT / "README.md"
NODES = DOCS / "nodes.md"
BENCHMARKS = DOCS / "benchmarks"

#: written by the report generators (``report``, ``confirm_report``, ``compare_rules``)
GENERATED = {"docs/report.md", "docs/study/confirmatory/report.md", "docs/study/rules.md",
             "docs/study/robust/report.md"}
#: generated pages whose study has not finished: allowed to be absent
PENDING: set = set()
#: the committed preregistration: byte-frozen
FROZEN = {"docs/study/protocol.md", "docs/study/robust/protocol.md"}
#: dated records and study logs (Markdown ones; the records in docs/benchmarks are text files)
RECORDS = {"docs/study/runlog.md", "docs/study/confirmatory/runlog.md",
           "docs/study/bounds_exploration.md"}
#: pages that may carry commit hashes because they do (the generated report names the code's and
#: the protocol's commits, the protocol its frozen digests)
HASHES_ALLOWED = {"docs/study/confirmatory/report.md", "docs/study/protocol.md",
                  "docs/study/robust/protocol.md", "docs/study/robust/report.md"}

README_MAX_LINES = 250
README_HEAD_LINES = 60


def rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def markdown_pages() -> list:
    """README.md and every Markdown file under docs/."""
    return [README, *sorted(DOCS.rglob("*.md"))]


def reference_pages() -> list:
    """The README and the pages a user reads as reference (no generated, frozen or dated ones)."""
    return [p for p in markdown_pages() if rel(p) not in GENERATED | FROZEN | RECORDS]


# --- the rules, each a function that returns what breaks it ---------------------------------

HASH = re.compile(r"(?<![\w.])(?=[0-9a-f]*[a-f])(?=[0-9a-f]*\d)[0-9a-f]{7,40}(?![\w-])")

FORBIDDEN = [re.compile(p, re.I) for p in (
    r"\b(this|previous|first|last|next|earlier|the) round\b",
    r"\bround[- ]\d\b",
    r"\bfixed since\b",
    r"\bbefore this change\b",
    r"\bbeside the study\b",
    r"\bnot committed\b",
    r"\b(earlier|previous|older) versions?\b",
    r"\bload average",
    r"\b20\d\d-[01]\d-[0-3]\d\b",                                 # a date
    r"\b([01]?\d|2[0-3]):[0-5]\d(:[0-5]\d)?\s*(UTC|GMT)\b",       # a clock time
    r"\b(at|from|until|till|since) ([01]?\d|2[0-3]):[0-5]\d\b",    # a clock time
)]

MACHINE_PATH = re.compile(r"(?<![\w.])(/work/|/root/|/home/|/tmp/)|\.\./shared\b")

LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


def commit_hashes(text: str) -> list:
    """Words that look like abbreviated or full commit hashes (7-40 hex digits, letters and
    digits both; a number in scientific notation is not one).
    """
    return HASH.findall(text)


def forbidden_words(text: str) -> list:
    """History of how the work went, dates and clock times: what a record holds, not a page."""
    return [m.group(0) for pattern in FORBIDDEN for m in pattern.finditer(text)]


def machine_paths(text: str) -> list:
    """Paths of one machine, and references outside the repository."""
    return [m.group(0) for m in MACHINE_PATH.finditer(text)]


def link_targets(text: str) -> list:
    """The targets of the Markdown links and images in ``text``."""
    return [m.group(1) for m in LINK.finditer(text)]


def anchors(text: str) -> set:
    """The anchors of a Markdown page's headings, as GitHub makes them (lower case, punctuation
    dropped, spaces to hyphens, a repeated heading numbered).
    """
    out, seen = set(), {}
    for line in text.splitlines():
        m = re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
        if not m:
            continue
        slug = re.sub(r"[^\w\- ]", "", m.group(1).lower()).replace(" ", "-")
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        out.add(slug if n == 0 else f"{slug}-{n}")
    return out


def broken_links(page: Path) -> list:
    """Relative links of ``page`` whose file does not exist, or whose anchor is not a heading of
    the Markdown page it names (URLs are not checked).
    """
    out = []
    text = page.read_text()
    for target in link_targets(text):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):
            continue
        path, _, anchor = target.partition("#")
        dest = page.parent / path if path else page
        if not dest.exists():
            out.append(target)
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest.read_text()):
            out.append(target)
    return out


def readme_problems(text: str) -> list:
    """The README's shape: short, and its head says how to run it and what it found."""
    out = []
    lines = text.splitlines()
    if len(lines) > README_MAX_LINES:
        out.append(f"{len(lines)} lines (at most {README_MAX_LINES})")
    head = "\n".join(lines[:README_HEAD_LINES])
    for what in ("make demo", "make test"):
        if what not in head:
            out.append(f"`{what}` is not in the first {README_HEAD_LINES} lines")
    if not re.search(r"\]\(docs/study/confirmatory/report\.md(#[^)]*)?\)", head):
        out.append("no link to docs/study/confirmatory/report.md in the first "
                   f"{README_HEAD_LINES} lines")
    return out


def unlisted(index: Path, docs: Path) -> list:
    """Pages (every .md under ``docs``) and records (every file of ``docs/benchmarks``) that the
    index does not link to.
    """
    listed = {(index.parent / t.split("#", 1)[0]).resolve()
              for t in link_targets(index.read_text())}
    wanted = {p for p in docs.rglob("*.md") if p != index}
    if (docs / "benchmarks").is_dir():
        wanted |= {p for p in (docs / "benchmarks").iterdir() if p.is_file()}
    return sorted(p.relative_to(docs).as_posix() for p in wanted if p.resolve() not in listed)


RECORD_FIELDS = {"command": r"(?im)^\W*command\W*:\s*\S",
                 "machine": r"(?im)^\W*machine\W*:\s*\S",
                 "date": r"(?im)^\W*date\W*:.*\b20\d\d-[01]\d-[0-3]\d\b"}


def record_problems(text: str) -> list:
    """What a record of docs/benchmarks lacks: its command, its machine, its date."""
    return [name for name, pattern in RECORD_FIELDS.items() if not re.search(pattern, text)]


def records() -> list:
    return sorted(p for p in BENCHMARKS.iterdir() if p.is_file() and p.name != "README.md")


# --- the code ---------------------------------------------------------------------------------

def _docs_tables():
    path = str(ROOT / "tools" / "docs_tables")
    loader = importlib.machinery.SourceFileLoader("docs_tables", path)
    spec = importlib.util.spec_from_loader("docs_tables", loader)
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    return mod


def test_parameter_tables_are_generated_from_the_code():
    p = subprocess.run([sys.executable, str(ROOT / "tools" / "docs_tables"), "--check"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr


def test_every_parameter_of_every_node_is_in_the_docs():
    mod = _docs_tables()
    text = "\n".join(page.read_text() for page in mod.PAGES)
    for node, table in mod.tables().items():
        assert f"<!-- BEGIN generated: parameters {node} -->" in text, node
        for name in table.names():
            assert f"| `{name}` |" in text, f"{node}: parameter {name} missing from the docs"


def test_every_topic_is_in_the_topic_table():
    from manipulator_sim import topics

    text = NODES.read_text()
    start = text.index("| topic | type |")
    table = text[start:text.index("The names live in `manipulator_sim.topics`", start)]
    for topic, type_name in topics.TYPES.items():
        if topic == topics.EPISODE_METRICS:
            continue  # headless recordings only (docs/recording.md)
        short = type_name.replace("/msg/", "/")
        assert f"| `{topic}` | `{short}` |" in table, \
            f"{topic} ({short}) missing from the topic table of {rel(NODES)}"


@pytest.mark.parametrize("page", reference_pages(), ids=rel)
def test_ros2_run_commands_exist(page):
    from ament_index_python.packages import get_package_prefix

    for pkg, exe in sorted(set(re.findall(r"ros2 run (\w+) (\w+)", page.read_text()))):
        prefix = get_package_prefix(pkg)
        assert (Path(prefix) / "lib" / pkg / exe).is_file(), \
            f"{rel(page)}: ros2 run {pkg} {exe}: no such executable"


# --- the rules on the docs --------------------------------------------------------------------

def test_readme_is_short_and_says_up_front_how_to_run_it_and_what_it_found():
    assert readme_problems(README.read_text()) == []


@pytest.mark.parametrize("page", markdown_pages(), ids=rel)
def test_no_commit_hashes(page):
    if rel(page) in HASHES_ALLOWED:
        pytest.skip("generated or frozen, and it names commits or digests")
    assert commit_hashes(page.read_text()) == []


@pytest.mark.parametrize("page", reference_pages(), ids=rel)
def test_no_history_dates_or_clock_times(page):
    assert forbidden_words(page.read_text()) == []


@pytest.mark.parametrize("page", reference_pages(), ids=rel)
def test_no_machine_paths_or_references_outside_the_repository(page):
    assert machine_paths(page.read_text()) == []


@pytest.mark.parametrize("page", markdown_pages(), ids=rel)
def test_relative_links_lead_to_files(page):
    assert broken_links(page) == []


def test_the_index_lists_every_page_and_record():
    assert unlisted(DOCS / "README.md", DOCS) == []


@pytest.mark.parametrize("record", records(), ids=lambda p: p.name)
def test_every_benchmark_file_is_a_record(record):
    assert record_problems(record.read_text()) == []


def test_the_exceptions_still_need_to_be_exceptions():
    for name in HASHES_ALLOWED:
        if name in PENDING and not (ROOT / name).is_file():
            continue   # a report not yet written (its study is still running)
        assert commit_hashes((ROOT / name).read_text()), f"{name} has no hash: drop its exception"
    for name in (GENERATED - PENDING) | FROZEN | RECORDS:
        assert (ROOT / name).is_file(), f"{name} is gone: drop it from the lists"


# --- each rule finds a bad sample -------------------------------------------------------------

@pytest.mark.parametrize("bad", [
    "built from commit 06bac24 in a worktree",
    "protocol 06c85074b72664384e99c0b3570f6d609047c74a",
    "(`de8a066`; `c224942`)",
])
def test_commit_hashes_are_found(bad):
    assert commit_hashes(bad)


@pytest.mark.parametrize("good", ["best cost 1.327637e-05", "10000 steps", "a decade", "0x1f"])
def test_numbers_are_not_commit_hashes(good):
    assert commit_hashes(good) == []


@pytest.mark.parametrize("bad", [
    "This round's soak", "the previous round's make demo", "the first round chose narrow boxes",
    "in the committed round-1 gains", "a failure, fixed since", "the plant before this change",
    "20 of 20 beside the study", "those runs are not committed", "earlier versions stamped",
    "load average 2.5-7.9", "measured on 2026-12-17", "committed at 09:19 UTC",
    "the first run started at 10:10",
])
def test_history_dates_and_clock_times_are_found(bad):
    assert forbidden_words(bad)


@pytest.mark.parametrize("good", [
    "the paper-scale run took 1 min 45 s", "ITSE 4.4e4 from the changed start",
    "round(rate_hz / marker_rate_hz) steps", "rounded once", "a ratio of 1:2",
])
def test_plain_text_is_not_history(good):
    assert forbidden_words(good) == []


@pytest.mark.parametrize("bad", [
    "git clone /work/main /tmp/fc", "cd /root/.cache", "see /home/me/notes",
    "the paper, in `../shared/paper.md`", "-o /tmp/disturbance_layout.json",
])
def test_machine_paths_are_found(bad):
    assert machine_paths(bad)


@pytest.mark.parametrize("good", ["docs/foxglove/layout.json", "/joint_states", "/tuning/config"])
def test_topics_and_repository_paths_are_not_machine_paths(good):
    assert machine_paths(good) == []


def test_broken_links_are_found(tmp_path):
    page = tmp_path / "page.md"
    (tmp_path / "there.md").write_text("# A title\n\n## 7. The `x` (y)\n\n## 7. The `x` (y)\n")
    page.write_text("# Here\n\n[ok](there.md) [ok](there.md#7-the-x-y) [ok](there.md#7-the-x-y-1)"
                    " [url](https://example.org/x.md) [ok](#here)\n"
                    "[gone](missing.md) ![gone](figures/none.png) [no anchor](there.md#b)"
                    " [no anchor](#nowhere)\n")
    assert broken_links(page) == ["missing.md", "figures/none.png", "there.md#b", "#nowhere"]


@pytest.mark.parametrize("bad, problem", [
    ("# T\n\n" + "line\n" * 300 + "make demo make test [r](docs/study/confirmatory/report.md)",
     "lines"),
    ("# T\n\nmake demo\n\n[r](docs/study/confirmatory/report.md)\n", "make test"),
    ("# T\n\nmake test\n\n[r](docs/study/confirmatory/report.md)\n", "make demo"),
    ("# T\n\nmake demo, make test\n\nsee docs/study/confirmatory/report.md\n", "no link"),
    ("# T\n" + "line\n" * 70 + "make demo make test [r](docs/study/confirmatory/report.md)\n",
     "make demo"),
])
def test_a_bad_readme_is_found(bad, problem):
    assert any(problem in p for p in readme_problems(bad)), readme_problems(bad)


def test_unlisted_pages_and_records_are_found(tmp_path):
    (tmp_path / "benchmarks").mkdir()
    (tmp_path / "study").mkdir()
    for name in ("a.md", "study/b.md", "benchmarks/c.txt", "benchmarks/d.txt"):
        (tmp_path / name).write_text("x")
    index = tmp_path / "README.md"
    index.write_text("* [a](a.md)\n* [c](benchmarks/c.txt)\n")
    assert unlisted(index, tmp_path) == ["benchmarks/d.txt", "study/b.md"]


@pytest.mark.parametrize("bad, missing", [
    ("# record: x\n# machine: AMD EPYC, 2 vCPUs\n# date: 2026-12-17\n1 2 3\n", "command"),
    ("# record: x\n# command: python tools/soak\n# date: 2026-12-17\n", "machine"),
    ("# command: python tools/soak\n# machine: AMD EPYC\n# date: yesterday\n", "date"),
])
def test_a_record_without_command_machine_or_date_is_found(bad, missing):
    assert record_problems(bad) == [missing]
