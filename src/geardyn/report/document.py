"""The report's document model and the sections every report has.

``Doc`` collects headings, paragraphs, lists, preformatted text, tables and figures and renders
them to Markdown (``report.md``, figures linked) and to one self-contained HTML page
(``report.html``: figures embedded as base64 PNG, CSS inline, a table of contents, verdict cells
coloured).  ``run_header``, ``settings_section`` and ``timings_section`` are the provenance,
settings and timing sections of the seed study's report and of a study on any model.
"""

from __future__ import annotations

import base64
import html
import json
import math
import re
from pathlib import Path

from ..study.claims import VERDICTS

# -- a tiny document model rendered to Markdown and HTML ------------------------------------------


class Doc:
    def __init__(self):
        self.blocks: list[tuple] = []

    def h(self, level: int, text: str):
        self.blocks.append(("h", level, text))

    def p(self, text: str):
        self.blocks.append(("p", text))

    def ul(self, items):
        self.blocks.append(("ul", list(items)))

    def pre(self, text: str):
        self.blocks.append(("pre", text))

    def table(self, headers, rows, cls: str = ""):
        self.blocks.append(("table", list(headers), [list(r) for r in rows], cls))

    def fig(self, path: Path, rel: str, caption: str):
        self.blocks.append(("fig", Path(path), rel, caption))

    # rendering --------------------------------------------------------------------------------
    def markdown(self) -> str:
        out = []
        for b in self.blocks:
            kind = b[0]
            if kind == "h":
                out.append("#" * b[1] + " " + b[2])
            elif kind == "p":
                out.append(b[1])
            elif kind == "ul":
                out.append("\n".join(f"- {x}" for x in b[1]))
            elif kind == "pre":
                out.append("```\n" + b[1].rstrip() + "\n```")
            elif kind == "table":
                esc = [[_md_cell(c) for c in r] for r in b[2]]
                lines = ["| " + " | ".join(_md_cell(c) for c in b[1]) + " |",
                         "|" + "---|" * len(b[1])]
                lines += ["| " + " | ".join(r) + " |" for r in esc]
                out.append("\n".join(lines))
            elif kind == "fig":
                out.append(f"![{b[3]}]({b[2]})\n\n*{b[3]}*")
        return "\n\n".join(out) + "\n"

    def html(self, title: str) -> str:
        body = []
        toc = []
        for b in self.blocks:
            kind = b[0]
            if kind == "h":
                anchor = f"s{len(toc)}"
                if b[1] == 2:
                    toc.append((anchor, b[2]))
                body.append(f'<h{b[1]} id="{anchor}">{html.escape(b[2])}</h{b[1]}>')
            elif kind == "p":
                body.append(f"<p>{html.escape(b[1])}</p>")
            elif kind == "ul":
                body.append("<ul>" + "".join(f"<li>{html.escape(str(x))}</li>" for x in b[1])
                            + "</ul>")
            elif kind == "pre":
                body.append(f"<pre>{html.escape(b[1])}</pre>")
            elif kind == "table":
                head = "".join(f"<th>{html.escape(str(c))}</th>" for c in b[1])
                rows = []
                for r in b[2]:
                    cells = []
                    for c in r:
                        s = str(c)
                        cls = f' class="v-{s.replace(" ", "-")}"' if s in VERDICTS else ""
                        cells.append(f"<td{cls}>{html.escape(s)}</td>")
                    rows.append("<tr>" + "".join(cells) + "</tr>")
                body.append(f'<table class="{b[3]}"><thead><tr>{head}</tr></thead><tbody>'
                            + "".join(rows) + "</tbody></table>")
            elif kind == "fig":
                data = base64.b64encode(b[1].read_bytes()).decode("ascii")
                body.append(f'<figure><img alt="{html.escape(b[3])}" '
                            f'src="data:image/png;base64,{data}"><figcaption>'
                            f"{html.escape(b[3])}</figcaption></figure>")
        nav = "".join(f'<li><a href="#{a}">{html.escape(t)}</a></li>' for a, t in toc)
        return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
                f"<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
                f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>"
                f"<nav><ol>{nav}</ol></nav><main>{''.join(body)}</main></body></html>\n")


_CSS = """
body{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;margin:0;color:#1a1a1a;
background:#fff;line-height:1.45}
nav{position:fixed;top:0;left:0;width:15rem;height:100%;overflow:auto;background:#f3f4f6;
font-size:.85rem;border-right:1px solid #ddd}
nav ol{padding-left:1.6rem}main{margin-left:16rem;padding:1rem 2rem;max-width:72rem}
h1{font-size:1.6rem}h2{border-bottom:2px solid #1f5fbf;padding-bottom:.2rem;margin-top:2.2rem}
table{border-collapse:collapse;margin:.6rem 0 1.2rem 0;font-size:.8rem}
th,td{border:1px solid #ccc;padding:.2rem .45rem;vertical-align:top;text-align:left}
th{background:#eef2f8}tr:nth-child(even) td{background:#fafafa}
td.v-agrees{background:#d9f2d9!important}td.v-disagrees{background:#f8d7d7!important}
td.v-partly-disagrees{background:#fbe8c8!important}td.v-inconclusive{background:#eee!important}
td.v-not-found{background:#f8d7d7!important}td.v-not-run{color:#888}
td.v-finding{background:#dde8fb!important}td.v-beyond-the-seed{background:#e8e1f5!important}
figure{margin:1rem 0 1.6rem 0}img{max-width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:.85rem;color:#444;margin-top:.3rem}
pre{background:#f6f8fa;padding:.6rem;overflow:auto;font-size:.8rem}
table.claims td:nth-child(3){max-width:22rem}td:first-child{white-space:nowrap}
"""


def _md_cell(c) -> str:
    return str(c).replace("|", "\\|").replace("\n", " ")


def _f(v, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return str(v)


def _pct(f, se=None) -> str:
    if f is None:
        return "-"
    return f"{100 * f:.1f}%" + (f" +- {100 * se:.2f}" if se is not None else "")


def _phi(res) -> str:
    """``φ = π`` (or 0, π/2, or the value) of a part's model, for captions."""
    phi = res.get("phi", (res.get("model") or {}).get("phi"))
    if phi is None:
        return "φ = ?"
    r = float(phi) / math.pi
    for num, den, txt in ((0, 1, "0"), (1, 1, "π"), (-1, 1, "-π"), (1, 2, "π/2"),
                          (-1, 2, "-π/2")):
        if abs(r - num / den) < 1e-12:
            return f"φ = {txt}"
    return f"φ = {float(phi):.6g}"


def _labels(v) -> str:
    """A list of labels as plain text (``1-0-0, 1-1-0``), a scalar as itself."""
    if isinstance(v, list | tuple):
        return ", ".join(str(x) for x in v) or "-"
    return str(v)


def _mults(m) -> str:
    if not m:
        return "-"
    out = []
    for re_, im in m:
        out.append(f"{re_:+.4f}" if abs(im) < 1e-12 else f"{re_:+.4f}{im:+.4f}j")
    return ", ".join(out)


#: inline reStructuredText markup and what it becomes in plain text (in this order)
_RST_INLINE = (
    (re.compile(r":[A-Za-z][\w.+-]*:`([^`]+)`"), r"\1"),   # :role:`text`, :math:`x^2`
    (re.compile(r"``([^`]+)``"), r"\1"),                    # ``literal``
    (re.compile(r"`([^`<]+?)\s*<[^>]+>`_{1,2}"), r"\1"),    # `text <link>`_
    (re.compile(r"`([^`]+)`_{0,2}"), r"\1"),                 # `interpreted`, `ref`_
    (re.compile(r"(?<![\w*])\*\*(?=\S)(.+?)(?<=\S)\*\*(?![\w*])"), r"\1"),  # **strong**
    (re.compile(r"(?<![\w*])\*(?=[^\s*])(.+?)(?<=[^\s*])\*(?![\w*])"), r"\1"),  # *emphasis*
)
_RST_UNDERLINE = re.compile(r"^\s*([=\-~^\"'`#*+])\1{2,}\s*$")
_RST_DIRECTIVE = re.compile(r"^\s*\.\.\s+[\w-]+::.*$")


def plain_text(rst: str) -> str:
    """reStructuredText (a module docstring) as plain text, the same rule everywhere: inline
    markup (roles, ``literals``, `interpreted text`, links, **strong**, *emphasis*) keeps its
    text, section underlines and directive lines (``.. math::``) are dropped, a paragraph's
    closing ``::`` becomes ``:``; line breaks and indentation (the equations) are kept."""
    out = []
    for line in rst.splitlines():
        if _RST_UNDERLINE.match(line) or _RST_DIRECTIVE.match(line):
            continue
        for pat, rep in _RST_INLINE:
            line = pat.sub(rep, line)
        line = re.sub(r"\s*::\s*$", lambda m: "" if m.group(0).startswith(" ") else ":",
                      line) if line.strip() != "::" else ""
        out.append(line.rstrip())
    return "\n".join(out).strip("\n")


def _read_json(path: Path, default=None):
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)
    except (OSError, json.JSONDecodeError):
        return default


def run_header(doc: Doc, run: Path, manifest) -> None:
    """The report's title, description and the run's provenance (directory, study file,
    versions, machine, engine fingerprint)."""
    st = manifest["settings"]
    env = manifest.get("environment", {})
    doc.h(1, f"geardyn study report: {manifest['study']['name']}")
    if st["study"].get("description"):
        doc.p(st["study"]["description"])
    pk = env.get("packages", {})
    # names, not machine paths: a report moved or compared between machines says the same
    doc.ul([f"run directory: {run.resolve().name} (the folder of this report)",
            f"study file: {Path(str(manifest['study']['source'])).name} (sha256 "
            f"{manifest['study']['text_sha256'][:16]}, copy in study.toml)",
            f"created {manifest.get('created')}, updated {manifest.get('updated')}",
            f"geardyn {env.get('geardyn')}, Python {env.get('python')}, numpy "
            f"{pk.get('numpy')}, numba {pk.get('numba')}, scipy {pk.get('scipy')}, xarray "
            f"{pk.get('xarray')}, zarr {pk.get('zarr')}, matplotlib {pk.get('matplotlib')}",
            f"machine: {env.get('platform')}, {env.get('cpu_count')} CPUs",
            f"engine fingerprint (sources of the numerics, numba/numpy/scipy versions): "
            f"{manifest.get('engine', '')[:16]}"])


def settings_section(doc: Doc, manifest):
    doc.h(2, "Study settings")
    rows = []
    for pname, p in manifest.get("parts", {}).items():
        s = {k: v for k, v in p["settings"].items() if k not in ("model", "formats")}
        rows.append([pname, p["kind"], json.dumps(s, separators=(", ", "=")), p["hash"][:12]])
    doc.table(["part", "kind", "settings", "hash"], rows)


def timings_section(doc: Doc, run: Path, manifest, results):
    doc.h(2, "Timings")
    hist = manifest.get("history", [])
    last = hist[-1]["parts"] if hist else {}
    rows, total = [], 0.0
    for pname in manifest.get("parts", {}):
        meta = _read_json(run / "parts" / pname / "part.json", {})
        sec = meta.get("seconds")
        total += sec or 0.0
        rows.append([pname, last.get(pname, "-"), _f(sec, 1) if sec is not None else "-",
                     meta.get("finished", "-")])
    rows.append(["total compute", "", _f(total, 1), ""])
    doc.table(["part", "status in the last run", "compute seconds", "computed at"], rows)
    if hist:
        doc.p(f"Runs of this directory: {len(hist)}; the last took {hist[-1]['seconds']:.1f} s "
              f"(wall clock, report excluded).")
