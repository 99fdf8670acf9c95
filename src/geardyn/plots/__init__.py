"""Publication-quality figures (matplotlib, Agg-safe).

``save_figure(fig, stem, formats, dpi)`` is the one way every figure of geardyn is written.
Figures are byte-reproducible: the same figure saved twice gives identical files (no creation
date in SVG or PDF, SVG element ids from a fixed salt instead of a random one).
"""

from __future__ import annotations

from pathlib import Path

from ..storage import atomic_path

#: the suffixes ``save_figure`` treats as a format (stripped from a stem that carries one)
FIGURE_FORMATS = ("png", "pdf", "svg")


def save_figure(fig, stem, formats=("png", "pdf", "svg"), dpi: int = 300,
                bbox_inches: str | None = "tight") -> list[Path]:
    """Save ``fig`` as ``stem.<fmt>`` for every format in ``formats``, each atomically (a
    temporary file renamed over the target, so an interrupted save leaves no partial file and
    an older figure intact); returns the paths.  A stem ending in a ``FIGURE_FORMATS`` suffix
    loses it; other dots stay (``diagram_b0.6``).  Missing folders are created."""
    stem = Path(stem)
    if stem.suffix.lstrip(".") in FIGURE_FORMATS:
        stem = stem.with_suffix("")
    import matplotlib

    out = []
    for fmt in formats:
        path = stem.parent / f"{stem.name}.{fmt}"
        with atomic_path(path) as tmp, matplotlib.rc_context({"svg.hashsalt": SVG_SALT}):
            fig.savefig(tmp, format=fmt, dpi=dpi, bbox_inches=bbox_inches,
                        metadata=REPRODUCIBLE_METADATA.get(fmt))
        out.append(path)
    return out


#: the salt of SVG element ids (matplotlib draws a random one per file without it)
SVG_SALT = "geardyn"
#: per format, the metadata that would differ between two saves of the same figure, removed
REPRODUCIBLE_METADATA = {"svg": {"Date": None}, "pdf": {"CreationDate": None, "ModDate": None}}
