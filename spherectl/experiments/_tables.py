"""Markdown tables of the report (a leaf module, shared by :mod:`.reproduce` and :mod:`.realistic`)."""
from __future__ import annotations

__all__ = ["md_table"]


def md_table(rows, cols, fmt=None):
    """A Markdown table of ``rows`` (dicts) with columns ``cols``; ``fmt`` maps a column to a format string.

    Examples
    --------
    >>> print(md_table([{"a": 1, "b": 0.5}], ["a", "b"], {"b": "{:.2f}"}), end="")
    | a | b |
    |---|---|
    | 1 | 0.50 |
    """
    fmt = fmt or {}
    head = "| " + " | ".join(cols) + " |\n|" + "---|" * len(cols) + "\n"
    body = "".join("| " + " | ".join(fmt.get(c, "{}").format(r[c]) for c in cols) + " |\n" for r in rows)
    return head + body
