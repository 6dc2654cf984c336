"""README.md, docs/ and the benchmarks' written results say what holds now: no diary.

A diary is what means nothing to someone who cloned the project: times of day, load averages, work periods
("session", "round"), git branches and commits, issue numbers, "before the change", "tried and not kept". The
history is in git. Not diary, and let through: equations and their numbers, version numbers, dates (of a
citation or of a benchmark's run), the physics' branches ("the high branch"), "at issue", links to issue
trackers, "a Python session", round-off, and a short "Alternatives considered" list (one line per alternative
with its measured reason).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = [p for p in (ROOT / "docs").iterdir() if p.suffix in (".md", ".rst")]
FILES = sorted([ROOT / "README.md", *DOCS, *(ROOT / "benchmarks").glob("*.md")])

_ORDINAL = r"(?:first|second|third|fourth|fifth|sixth|seventh|eighth|ninth|tenth|next|last|previous|later)"
#: what a diary sentence holds -> the pattern that finds it (case-insensitive)
DIARY = {
    "a time of day": r"(?<![\w\[:.])(?:[01]?\d|2[0-3]):[0-5]\d(?::[0-5]\d)?(?![\w\]:])|\bUTC\b",
    "a load average": r"\bload averages?\b|\bload\s*(?:~|of\s+)?\d",
    "a work period": r"(?<!python )(?<!ipython )(?<!interactive )(?<![\"'])\bsessions?\b(?![- ](?:fixtures?|scoped?)\b)"
    r"|\bwork(?:ing)?[- ]periods?\b|\b" + _ORDINAL + r" round\b(?! of\b)|\bround \d+\b",
    "a time word": r"\b(?:this|that|the same|the next|the previous) (?:morning|afternoon|evening|day|minute|hour)\b"
    r"|\b(?:earlier|later) (?:that|the same|this) day\b|\byesterday\b|\btomorrow\b",
    "a git branch or commit": r"\bbranch(?:es)? [a-z][\w-]*\d[\w-]*\b|\(branch (?!high\b|low\b)[a-z][\w-]*[,)]"
    r"|\brebased?\b|(?<![\w.#/-])(?=[0-9a-f]{0,39}\d)(?=[0-9a-f]{0,39}[a-f])[0-9a-f]{7,40}(?![\w.-])",
    "an issue number": r"\b(?:issues?|PR|pull requests?|tickets?)\s*#?\d+|(?<![\w&/])#\d+\b",
    "a before and after": r"\b(?:before|after|since) (?:the|this|that|these|those|our) "
    r"(?:change|changes|work|refactor|fix|commit|merge|session|branch)\b|\bwhat changed\b",
    "a tried and not kept": r"\btried and (?:not kept|dropped|abandoned|rejected|reverted)\b|\bnot kept\b",
    "the people at work": r"\bthe lead\b(?![-\w])|\bagents?\b",
}
PATTERNS = {name: re.compile(pattern, re.I) for name, pattern in DIARY.items()}
URL = re.compile(r"<?https?://[^\s)>\]]+>?")


def diary(text: str) -> list[str]:
    """Every diary phrase in `text`: 'line N: what (the phrase)'. Links are left out (an issue tracker's URL
    is a citation)."""
    found = []
    for n, line in enumerate(text.splitlines(), 1):
        bare = URL.sub("", line)
        for name, pattern in PATTERNS.items():
            found += [f"line {n}: {name} ({m.group(0)!r})" for m in pattern.finditer(bare)]
    return found


#: Sentences a diary holds, one per pattern and more: each must be found.
DIARY_SENTENCES = [
    "Measured at 14:19 UTC on an idle machine.",
    "bench_startup.py, 11:45, best of 3",
    "run at 9:05 beside the suite",
    "at a load average of 8-10, so the wall times are larger",
    "one full spectrum 0.385 s (load 2.6-4.7)",
    "(load ~1-3)",
    "Measured in the seventh session.",
    "the numbered work periods",
    "The second round was checked the same way.",
    "Branch stabspeed2 (later that day): the ladder.",
    "(branch coldq): the walk",
    "the same command on main at 6bb3a16, earlier that day",
    "the same minute (load 4.3)",
    "Issue 17's targets are met.",
    "closed by issue 18",
    "see #17 for the profile",
    "the base state took 0.29 s before the change",
    "What changed: the walk replaces the scan.",
    "Tried and not kept: complex64 (no faster).",
    "Seventh session, measured, not kept.",
    "a quiet machine shows what the lead re-measures",
    "beside two other agents",
]
#: Sentences that are not diary although they share words with one: none may be found.
NOT_DIARY = [
    "What is at issue here is the bed surface, not the wall.",
    "numba marks pycc deprecated (https://github.com/numba/numba/issues/8215, [numba#8215](https://x.org/8215)).",
    "The high branch and the low branch meet at the fold; a solve returns the branch asked for.",
    "`ektdae.solve(R=14, Q=150, branch='low')` and `ektdae solve --branch low`",
    "(branch high) is the dense one",
    "equations (3.8)-(3.22), eqs 2.1-2.16, table 1, section 5.1",
    "Python 3.11.7, numba 0.68.1, SUNDIALS 7.1",
    "Islam, Jenkins & Das (2022), J. Fluid Mech. 936, A3; measured 2026-12-18.",
    "the round-off of the logarithms; rounded to 6 digits; a netCDF round trip; a second round of bisection",
    "main() called in a Python session changes nothing; pytest's session fixtures; scope='session'",
    "the extension modules load in 2 ms; load_callbacks(Params()); the loaded kernels",
    "`X[1:10]`, `a[:, 12:30]` and `a[12:30, :]`",
    "the leading mode of the lead-in; the mode 0 at k = 0",
    "## 5. Tests",
    "Alternatives considered: complex64 eigenvalues (no faster: 0.39 s against 0.39 s).",
    "1e-11, 5e-9, 0x1.8p+3, model hash in every result, dlnQ_dlnp",
    "before the fold the slope is positive; after the onset a bed exists",
]


@pytest.mark.parametrize("sentence", DIARY_SENTENCES)
def test_a_diary_sentence_is_found(sentence):
    assert diary(sentence), sentence


@pytest.mark.parametrize("sentence", NOT_DIARY)
def test_what_is_not_diary_passes(sentence):
    assert not diary(sentence), diary(sentence)


def test_every_pattern_finds_one_of_the_diary_sentences():
    for name, pattern in PATTERNS.items():
        assert any(pattern.search(URL.sub("", s)) for s in DIARY_SENTENCES), name


def test_the_files_are_there():
    names = {p.relative_to(ROOT).as_posix() for p in FILES}
    assert {"README.md", "docs/architecture.md", "docs/performance.md", "benchmarks/RESULTS.md"} <= names


#: Files whose rewrite is under way elsewhere, with what is left: they fail this test until it lands (strict: an
#: entry whose file is clean fails, so that it goes).
PENDING: dict[str, str] = {}


@pytest.mark.parametrize("path", FILES, ids=[p.relative_to(ROOT).as_posix() for p in FILES])
def test_no_diary(path, request):
    name = path.relative_to(ROOT).as_posix()
    if name in PENDING:
        request.applymarker(pytest.mark.xfail(reason=PENDING[name], strict=True))
    found = diary(path.read_text())
    assert not found, f"{path.relative_to(ROOT)}:\n" + "\n".join(found)
