"""The published page's figures as PNG files: drawn at ``FIGURE_DPI`` and re-encoded with
Pillow (no metadata, deterministic); one larger than ``MAX_FIGURE_BYTES`` is stored with a
256-colour palette, then downscaled by the factors of ``DOWNSCALE`` until it fits, else
publishing fails with a one-line error."""

from __future__ import annotations

import io

from lpsph import LpsphError

MAX_FIGURE_BYTES = 250_000  # [B] one PNG (the page's limit: publish.MAX_FIGURE_BYTES)
FIGURE_DPI = 150  # [1/inch] before any downscaling
DOWNSCALE = (1.0, 0.8, 0.64, 0.5, 0.4, 0.32, 0.25)  # linear factors tried in turn


def fit_png(data: bytes, name: str, limit: int | None = None) -> bytes:
    """A PNG (bytes) re-encoded to at most ``limit`` bytes (default MAX_FIGURE_BYTES): as it
    is, then with a 256-colour palette (fast octree, no dithering: deterministic), then with
    the palette downscaled by the factors of DOWNSCALE; LpsphError if none fits."""
    from PIL import Image

    limit = MAX_FIGURE_BYTES if limit is None else limit
    with Image.open(io.BytesIO(data)) as im:
        im.load()
        base = im.convert("RGB")

    def encode(img) -> bytes:
        buf = io.BytesIO()
        img.save(buf, format="PNG", optimize=True)
        return buf.getvalue()

    out = encode(base)
    if len(out) <= limit:
        return out
    for scale in DOWNSCALE:
        img = base if scale == 1.0 else base.resize(
            (max(1, round(base.width * scale)), max(1, round(base.height * scale))),
            Image.Resampling.LANCZOS)
        out = encode(img.quantize(colors=256, method=Image.Quantize.FASTOCTREE,
                                  dither=Image.Dither.NONE))
        if len(out) <= limit:
            return out
    raise LpsphError(f"figure {name} does not fit in {limit / 1000:g} kB as a PNG, even at "
                     f"{DOWNSCALE[-1]:g} of its size with 256 colours")


def figure_png(fig, name: str, tight: bool, limit: int | None = None) -> bytes:
    """A matplotlib figure as the page's PNG (fit_png to limit), closed after; tight: with
    tight_layout first (not for the frame figures, which lay themselves out)."""
    from lpsph.pipeline.plotting import pyplot

    if tight:
        fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=FIGURE_DPI)
    pyplot().close(fig)
    return fit_png(buf.getvalue(), name, limit)
