"""A report's self-contained HTML page (``report.html``), from the document model of vphri_mj.report.document.

The page stands alone, so that it can be filed, mailed or opened on a machine with no network: its
styles are inline, every image is a ``data:`` URI, and a Content-Security-Policy forbids the page any
resource that is not (``default-src 'none'``), so that a stray reference fails loudly in the browser
test instead of silently at a reader's desk. Its print styles lay it out on A4, repeat a table's
header on every page it spans, never split a row, or a figure from its caption, and keep headings
with what follows. Every text is escaped.
"""

from __future__ import annotations

import html
import os
from pathlib import Path

from ..core.outputs import atomic_write_text
from .document import Block, Image, KeyValues, Numbers, Paragraph, Preformatted, Report, Section, Table, default_format

#: Only inline styles and data: images; nothing else may load (no script, font, frame or connection).
CSP = "default-src 'none'; img-src data:; style-src 'unsafe-inline'; base-uri 'none'; form-action 'none'"

CSS = """
:root { color: #1a1a1a; background: #fff; }
body { font: 10.5pt/1.45 "DejaVu Sans", "Liberation Sans", Arial, sans-serif; max-width: 48rem; margin: 2rem auto;
  padding: 0 1rem; }
h1 { font-size: 1.7em; margin: 0 0 .2em; } h2 { font-size: 1.3em; margin: 1.6em 0 .5em; border-bottom: 1px solid #999; }
h3 { font-size: 1.1em; margin: 1.2em 0 .4em; } h4 { font-size: 1em; margin: 1em 0 .3em; }
.subtitle { color: #444; margin: 0 0 1em; }
table { border-collapse: collapse; margin: .6em 0 1em; font-size: .92em; }
th, td { border: 1px solid #bbb; padding: .2em .5em; text-align: left; vertical-align: top; }
thead th { background: #eee; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
table.kv th { background: #f4f4f4; font-weight: 600; } caption { caption-side: top; text-align: left;
  font-weight: 600; padding: 0 0 .3em; }
.scope { border: 1px solid #999; background: #fafafa; padding: .4em .8em; margin: 0 0 1.2em; }
.scope table.kv { margin: .2em 0; } .scope table.kv, .scope th, .scope td { border: none; }
figure { margin: 1em 0; } figure img { display: block; max-width: 100%; height: auto; }
figcaption { font-size: .92em; margin-top: .3em; }
pre { background: #f4f4f4; border: 1px solid #ccc; padding: .5em .7em; white-space: pre-wrap;
  overflow-wrap: anywhere; font: .88em/1.35 "DejaVu Sans Mono", "Liberation Mono", monospace; }
.pre-caption { font-weight: 600; margin: .6em 0 .2em; }
@page { size: A4; margin: 16mm 14mm 18mm; }
@media print {
  body { max-width: none; margin: 0; padding: 0; font-size: 9.5pt; }
  th, td { padding: .1em .3em; }
  section.page-break { break-before: page; page-break-before: always; }
  h1, h2, h3, h4, caption, .pre-caption { break-after: avoid; page-break-after: avoid; }
  thead { display: table-header-group; }
  tr, figure, pre, .scope, table.kv { break-inside: avoid; page-break-inside: avoid; }
  p { orphans: 3; widows: 3; }
}
"""


def _e(text: str) -> str:
    return html.escape(text, quote=True)


def _kv_html(kv: KeyValues, cls: str = "kv") -> str:
    rows = "".join(f'<tr><th scope="row">{_e(k)}</th><td>{_e(default_format(v))}</td></tr>' for k, v in kv.items)
    cap = f"<caption>{_e(kv.caption)}</caption>" if kv.caption else ""
    return f'<table class="{cls}">{cap}<tbody>{rows}</tbody></table>'


def _table_html(t: Table, n: int) -> str:
    cap = f"<caption>Table {n}. {_e(t.caption)}</caption>" if t.caption else f"<caption>Table {n}.</caption>"
    head = "".join(f'<th scope="col">{_e(h)}</th>' for h in t.header)
    opening = ['<td class="num">' if numeric else "<td>" for numeric in t.numeric_columns()]
    body = "".join("<tr>" + "".join(f"{o}{_e(s)}</td>" for o, s in zip(opening, row, strict=True)) + "</tr>"
                   for row in t.cells())
    return f'<table class="data">{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def _image_html(im: Image, n: int) -> str:
    w, h = im.size
    alt = im.alt or im.caption
    return (f'<figure><img src="{im.data_uri()}" width="{w}" height="{h}" alt="{_e(alt)}">'
            f"<figcaption>Figure {n}. {_e(im.caption)}</figcaption></figure>")


def _block_html(b: Block, depth: int, numbers: Numbers) -> str:
    if isinstance(b, Paragraph):
        return f"<p>{_e(b.text)}</p>"
    if isinstance(b, KeyValues):
        return _kv_html(b)
    if isinstance(b, Table):
        return _table_html(b, numbers.next_table())
    if isinstance(b, Image):
        return _image_html(b, numbers.next_figure())
    if isinstance(b, Preformatted):
        cap = f'<p class="pre-caption">{_e(b.caption)}</p>' if b.caption else ""
        return f"{cap}<pre>{_e(b.text)}</pre>"
    if not isinstance(b, Section):  # pragma: no cover - Section.__post_init__ admits no other block
        raise TypeError(f"not a report block: {type(b).__name__}")
    level = min(depth + 1, 6)
    cls = ' class="page-break"' if b.page_break else ""
    inner = "\n".join(_block_html(c, depth + 1, numbers) for c in b.blocks)
    return f"<section{cls}><h{level}>{_e(b.title)}</h{level}>\n{inner}\n</section>"


def to_html(report: Report) -> str:
    """The report as one self-contained HTML page."""
    numbers = Numbers()
    sections = "\n".join(_block_html(s, 1, numbers) for s in report.sections)
    subtitle = f'<p class="subtitle">{_e(report.subtitle)}</p>' if report.subtitle else ""
    scope = f'<div class="scope">{_kv_html(report.scope)}</div>' if report.scope.items else ""
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f'<meta http-equiv="Content-Security-Policy" content="{_e(CSP)}">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{_e(report.title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n"
        f"<header><h1>{_e(report.title)}</h1>{subtitle}{scope}</header>\n"
        f"{sections}\n</body>\n</html>\n"
    )


def write_html(report: Report, path: str | os.PathLike) -> Path:
    """Write ``to_html(report)`` to `path` atomically (the whole page is made before anything is written)."""
    return atomic_write_text(path, to_html(report))

