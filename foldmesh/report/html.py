"""A self-contained HTML page: inline CSS, tables, PNG images embedded as base64.

The page needs no server and no network: it opens from ``file://``.
"""

from __future__ import annotations

import base64
import html

__all__ = ["page", "table", "image", "section", "fmt", "Raw", "swatch", "legend"]

_CSS = """
body { font-family: system-ui, -apple-system, 'Segoe UI', sans-serif; margin: 2em auto; max-width: 1500px;
       padding: 0 1.5em; color: #222; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; } h2 { font-size: 1.25em; margin-top: 1.8em;
     border-bottom: 1px solid #ccc; padding-bottom: 0.2em; }
p.meta { color: #666; margin-top: 0; }
table { border-collapse: collapse; margin: 0.6em 0 1em; font-size: 0.92em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.7em; text-align: right; }
th { background: #f0f0f0; } td.text, th.text { text-align: left; }
td.pass { color: #1a7f37; font-weight: 600; } td.fail { color: #c62828; font-weight: 600; }
figure { display: inline-block; margin: 0.4em 0 1em 0; vertical-align: top; }
figure img { width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.85em; color: #555; }
.grid { display: flex; flex-wrap: wrap; gap: 1em; align-items: flex-start; }
.grid figure { flex: 0 1 calc(50% - 0.5em); min-width: 320px; }
.grid.wide figure { flex-basis: 100%; }
caption { caption-side: top; text-align: left; color: #555; font-size: 0.9em; padding: 0.2em 0; }
span.swatch { display: inline-block; width: 0.9em; height: 0.9em; border: 1px solid #555; margin-right: 0.35em;
              vertical-align: -0.1em; }
ul.legend { list-style: none; padding: 0; margin: 0.3em 0 0.8em; display: flex; flex-wrap: wrap; gap: 0.4em 1.4em;
            font-size: 0.9em; }
p.note { color: #555; font-size: 0.9em; }
"""


class Raw(str):
    """Text that is already HTML (a swatch, a link): table cells insert it as it is."""


def fmt(value, digits: int = 6) -> str:
    """A number as text: integers exactly, floats with ``digits`` significant digits."""
    if isinstance(value, Raw):
        return str(value)
    if isinstance(value, bool) or value is None:
        return html.escape(str(value))
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return html.escape(str(value))


def table(header: list[str], rows: list[list], *, classes: list[list[str]] | None = None,
          caption: str | None = None) -> str:
    """An HTML table; text cells left-aligned, numbers right-aligned, optional per-cell classes.

    Numeric columns name their unit in the header, e.g. ``"volume (m³)"``;
    ``caption`` says what the table shows (its legend).
    """
    def cell(tag, value, extra=""):
        kind = "text" if isinstance(value, str) and not extra else extra
        attr = f' class="{kind}"' if kind else ""
        return f"<{tag}{attr}>{fmt(value)}</{tag}>"

    head = "".join(f'<th class="text">{html.escape(h)}</th>' if k == 0 else f"<th>{html.escape(h)}</th>"
                   for k, h in enumerate(header))
    body = []
    for r, row in enumerate(rows):
        extra = classes[r] if classes else [""] * len(row)
        body.append("<tr>" + "".join(cell("td", v, e) for v, e in zip(row, extra)) + "</tr>")
    title = f"<caption>{html.escape(caption)}</caption>" if caption else ""
    return f"<table>{title}<thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def swatch(color: str) -> Raw:
    """A small square of ``color`` (the legend's key of a material or surface)."""
    return Raw(f'<span class="swatch" style="background:{html.escape(color)}"></span>')


def legend(items: list[tuple[str, str]], *, title: str = "Legend") -> str:
    """Colour keys: (CSS colour, label) pairs as a list with swatches."""
    entries = "".join(f"<li>{swatch(c)}{html.escape(label)}</li>" for c, label in items)
    return f'<div class="legend"><strong>{html.escape(title)}</strong><ul class="legend">{entries}</ul></div>'


def image(png: bytes, caption: str, *, alt: str | None = None) -> str:
    """A figure with the PNG embedded as a data URI."""
    data = base64.b64encode(png).decode("ascii")
    return (f'<figure><img src="data:image/png;base64,{data}" alt="{html.escape(alt or caption)}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>")


def section(title: str, *parts: str, note: str | None = None) -> str:
    """A titled section of the page."""
    intro = f"<p>{html.escape(note)}</p>" if note else ""
    return f"<section><h2>{html.escape(title)}</h2>{intro}{''.join(parts)}</section>"


def page(title: str, meta: str, sections: list[str]) -> str:
    """The whole page."""
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>"
            f"<h1>{html.escape(title)}</h1><p class=\"meta\">{html.escape(meta)}</p>"
            + "".join(sections) + "</body></html>\n")
