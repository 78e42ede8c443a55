"""Generated spans in hand-written pages.

A page marks what a generator writes with HTML comments, which Markdown does not show::

    ... removes <!-- generated: removed_27k -->26.8<!-- end --> % at 27k ...

    <!-- generated: main_job -->
    ```
    (a block)
    ```
    <!-- end -->

The prose around a span is the page's own; the text inside it is the generator's. A span
can be inline or a block of lines (then the text keeps its own newlines).
"""

from __future__ import annotations

import re

SPAN = re.compile(r"<!-- generated: ([A-Za-z0-9_.-]+) -->(.*?)<!-- end -->", re.S)


def spans(text: str) -> dict[str, str]:
    """The generated spans of ``text``, by name; a name used twice must hold the same."""
    out = {}
    for m in SPAN.finditer(text):
        name, body = m.group(1), m.group(2)
        if out.get(name, body) != body:
            raise ValueError(f"span {name!r} appears twice with different text")
        out[name] = body
    return out


def _body(old: str, new: str) -> str:
    """``new`` laid out like ``old``: a block span keeps its text on lines of its own."""
    if old.startswith("\n"):
        return "\n" + new.strip("\n") + "\n"
    return new


def fill(text: str, values: dict[str, str]) -> str:
    """``text`` with every span that ``values`` names replaced by its value; a span the
    page has and ``values`` lacks, or the reverse, is an error (a renamed span would
    otherwise go stale unseen)."""
    found = set(spans(text))
    if found != set(values):
        raise KeyError(f"spans on the page {sorted(found)} differ from the generator's "
                       f"{sorted(values)}")

    def replace(m):
        return (f"<!-- generated: {m.group(1)} -->{_body(m.group(2), values[m.group(1)])}"
                "<!-- end -->")

    return SPAN.sub(replace, text)


def differences(text: str, values: dict[str, str]) -> list[str]:
    """One line for each span of ``text`` whose content differs from ``values``."""
    try:
        expected = fill(text, values)
    except KeyError as e:
        return [str(e)]
    have, want = spans(text), spans(expected)
    return [f"{name}: the page has {have[name].strip()!r}, the generator gives "
            f"{want[name].strip()!r}" for name in want if have[name] != want[name]]


NUMBER = re.compile(r"(?<![\w.^/])[+-]?\d+(?:[.,]\d+)*(?:e[+-]?\d+)?(?:x(?!\w))?(?![\w.]\d|[\w])")
"""A number in prose: ``26.7``, ``1.6e-14``, ``-6.2e-3``, ``125,000``, ``10x``; not the
digits of a name (``laser_27k``, ``27k``, ``2h``), of a power (``dx^2``) or after a slash
(``dx^3/2``)."""


def typed_numbers(text: str, allowed=()) -> list[str]:
    """Every number of ``text`` outside its generated spans and outside the matches of
    the patterns ``allowed`` (what a page may type: definitions, inputs), as ``"line N:
    number in '...context...'"``."""
    def blank(m):
        return re.sub(r"[^\n]", " ", m.group(0))

    text = SPAN.sub(blank, text)
    text = re.sub(r"\]\([^)]*\)", blank, text)  # link targets
    for pattern in allowed:
        text = re.sub(pattern, blank, text)
    found = []
    for m in NUMBER.finditer(text):
        line = text.count("\n", 0, m.start()) + 1
        context = " ".join(text[max(0, m.start() - 30):m.end() + 30].split())
        found.append(f"line {line}: {m.group(0)} in {context!r}")
    return found
