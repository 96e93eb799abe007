"""``summary.md``: the report's tables and findings as Markdown, without figures (for a terminal or a diff)."""

from __future__ import annotations

from graspflow.report.model import Report, ReportTable, Section


def render_markdown(report: Report) -> str:
    lines = [f"# {report.title}", ""]
    for section in report.sections:
        lines += _section(section)
    lines += ["## Environment", "", *_table(report.environment)]
    return "\n".join(lines).rstrip() + "\n"


def _section(section: Section) -> list[str]:
    label = f" ({section.label})" if section.label else ""
    lines = [f"## {section.heading}{label}", "", f"*{section.method}*", ""]
    lines += [f"> {text}" for text in section.paper] + [""]
    lines += [*section.ran, ""] if section.ran else []
    lines += [f"- missing: {text}" for text in section.missing] + ([""] if section.missing else [])
    lines += [f"- `{row.path}` sha256 {row.sha256[:12]}" for row in section.artifacts]
    lines += [""] if section.artifacts else []
    for table in section.tables:
        lines += _table(table)
    lines += [f"Figure: {figure.caption} (`{figure.source}`)" for figure in section.figures]
    lines += [""] if section.figures else []
    lines += [*section.discussion, ""]
    return lines


def _table(table: ReportTable) -> list[str]:
    def row(cells: list[str]) -> str:
        return "| " + " | ".join(cell.replace("|", "/") for cell in cells) + " |"

    return [
        f"**{table.caption}**",
        "",
        row(table.header),
        row(["---"] * len(table.header)),
        *(row([cell.text for cell in cells]) for cells in table.rows),
        "",
    ]
