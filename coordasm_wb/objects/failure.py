"""The Status line and the report-view text of a failed recompute: six refused candidates' reasons make a line
of 1500 characters, too long to read in the property editor; the report view gets each on its own line."""

from __future__ import annotations

from coordasm_wb.objects import properties


def failure_texts(exc: BaseException, reason: str) -> tuple[str, str]:
    """(Status reason, report-view text) of a failed recompute whose one-line reason is `reason`: where several
    candidates were refused, the Status keeps the first one's reason and counts the others, and the report
    view lists every one on its own line.  Else the reason for both."""
    lines = candidate_lines(exc)
    if len(lines) < 2 or lines[0] not in reason:
        return reason, reason
    head = reason[: reason.index(lines[0])]
    short = f"{head}{lines[0]} (and {len(lines) - 1} more candidates refused: see the report view)"
    return short, head.rstrip() + "\n" + "\n".join(f"  {line}" for line in lines)


def candidate_lines(exc: BaseException) -> list[str]:
    """Each refused candidate's reason (core.pipeline.candidate_reason, in the properties' names) from the
    failed design in exc or its causes; [] where there is none (a bad input, a failure outside core.design)."""
    seen: BaseException | None = exc
    while seen is not None:
        record = getattr(getattr(seen, "result", None), "record", None)
        tried = record.get("candidates_tried") if isinstance(record, dict) else None
        if tried:
            from core.pipeline import candidate_reason  # core designed, so it is importable

            return [properties.in_property_names(candidate_reason(t)) for t in tried]
        seen = seen.__cause__
    return []
