"""Self-contained HTML reports: one file, no network, every figure and video embedded as a data: URI.

The run report (:mod:`sim.report.html`), a campaign's and the tuner's (their ``summary.md`` as a page,
:func:`markdown_page`) are all built here, so they look alike and none of them can point outside itself: a
relative image is read and embedded, and a file that is missing is an error naming it, never a broken image.
"""

from __future__ import annotations

import base64
import html
import re
from collections.abc import Iterable, Sequence
from pathlib import Path

import markdown as md_lib

REPORT_NAME = "report.html"
"""Every report's file name, beside the summary it renders."""
MIME = {".png": "image/png", ".gif": "image/gif", ".mp4": "video/mp4"}
STYLE = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1400px; padding: 0 1em;
       color: #1d1d1f; line-height: 1.45; }
h1 { font-size: 1.6em; } h2 { margin-top: 1.8em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.86em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.5em; vertical-align: top; text-align: left; }
th { background: #f2f2f2; }
.scroll { overflow-x: auto; }
figure { margin: 1em 0; } figure img, video { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.85em; color: #555; }
.holds { color: #11772d; font-weight: bold; } .fails { color: #b3261e; font-weight: bold; }
pre { background: #f7f7f7; padding: 0.6em; overflow-x: auto; font-size: 0.8em; }
code { font-size: 0.92em; }
"""


class PageError(RuntimeError):
    """A report that cannot be written whole (a figure or video it should embed is missing)."""


def data_uri(path: Path) -> str:
    mime = MIME.get(path.suffix.lower())
    if mime is None:
        raise PageError(
            f"{path}: cannot embed a {path.suffix or 'suffix-less'} file ({', '.join(MIME)} only)"
        )
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise PageError(f"cannot embed {path}: {exc}; write it first") from exc
    return f"data:{mime};base64,{base64.b64encode(data).decode('ascii')}"


def esc(text: object) -> str:
    return html.escape(str(text), quote=True)


def figure(path: Path, caption: str) -> str:
    return (
        f'<figure><img src="{data_uri(path)}" alt="{esc(path.stem)}">'
        f"<figcaption>{esc(caption)}</figcaption></figure>"
    )


def video(path: Path, caption: str) -> str:
    # muted + playsinline: browsers allow such a video to start without a click
    return (
        f'<figure><video id="animation" controls muted playsinline preload="auto" src="{data_uri(path)}">'
        f"</video><figcaption>{esc(caption)}</figcaption></figure>"
    )


def table(
    header: Sequence[str],
    rows: Iterable[Sequence[str]],
    css_class: str = "",
    raw: bool = False,
) -> str:
    """A table; cells are escaped unless ``raw`` (cells already HTML)."""
    cell = (lambda c: c) if raw else esc
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(f"<td>{cell(c)}</td>" for c in r) + "</tr>" for r in rows
    )
    cls = f' class="{css_class}"' if css_class else ""
    return f'<div class="scroll"><table{cls}><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></div>'


_IMG_SRC = re.compile(r'(<img\b[^>]*\bsrc=")([^"]+)(")')


def markdown_html(text: str, base: Path) -> str:
    """Markdown (the summaries' subset: headings, lists, tables, images, emphasis, code) as HTML, every image
    read from ``base`` and embedded."""
    body = md_lib.markdown(text, extensions=["tables"], output_format="html")

    def embed(m: re.Match[str]) -> str:
        src = html.unescape(m.group(2))
        if src.startswith("data:"):
            return m.group(0)
        if re.match(r"^[a-z]+://", src):
            raise PageError(
                f"{src}: a report embeds its images, it does not link to them"
            )
        return m.group(1) + data_uri(base / src) + m.group(3)

    return (
        _IMG_SRC.sub(embed, body)
        .replace("<table>", '<div class="scroll"><table>')
        .replace("</table>", "</table></div>")
    )


def page(title: str, body: Iterable[str]) -> str:
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{esc(title)}</title><style>{STYLE}</style></head>\n<body>\n"
        + "\n".join(body)
        + "\n</body></html>\n"
    )


def write(path: Path, title: str, body: Iterable[str]) -> Path:
    """The page at ``path``, complete or not at all."""
    text = page(title, body)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return path


def markdown_page(md_path: Path, out: Path | None = None) -> Path:
    """``summary.md`` as a self-contained ``report.html`` beside it (its images embedded)."""
    text = md_path.read_text(encoding="utf-8")
    first = next((ln for ln in text.splitlines() if ln.startswith("# ")), md_path.stem)
    title = re.sub(r"[`*]", "", first.lstrip("# "))
    return write(
        out or md_path.with_name("report.html"),
        title,
        [markdown_html(text, md_path.parent)],
    )
