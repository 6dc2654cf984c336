"""REPORT.md is a list of sections (issue 18): another part of the report is one function appended to
`report.SECTIONS`; its lines go where it stands and its checks join the qualitative statements."""

from __future__ import annotations

from ektdae.paper import Results, report


def test_a_section_is_one_function_appended(monkeypatch):
    def extra(results):
        return report.Section(["", "## Stability", "", "all stable"], [("a new statement", "measured", "yes")])

    monkeypatch.setattr(report, "SECTIONS", [*report.SECTIONS, extra])
    text = report.report_text(Results({}), {})
    assert text.startswith("# ektdae against the paper\n")
    assert "## Critical volume fraction" in text and "\n## Stability\n\nall stable\n" in text
    assert text.index("## Stability") < text.index("## Qualitative statements")
    assert "| a new statement | measured | yes |" in text


def test_without_runs_the_report_holds_the_tables_it_can():
    text = report.report_text(Results({}), {"fig10": "no_convergence: stalled"})
    assert "## Section 5.1" not in text and "## Qualitative statements" not in text
    assert text.endswith("## Runs that did not converge\n\n- fig10: no_convergence: stalled\n")
