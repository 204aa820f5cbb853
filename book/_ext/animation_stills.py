"""A still image beside each animation of the chapters, for the PDF, which cannot play one.

The chapters show the arm moving with ``plotting.animate_arm``: matplotlib's ``to_jshtml``, an
HTML output (its frames as base64 PNG inside a script).  myst-nb keeps every representation
of an output and lets each builder pick one (``text/html`` for the HTML book; LaTeX takes
``image/png`` and never ``text/html``, so it would print ``<IPython.core.display.HTML object>``).
This transform adds to such an output an ``image/png`` representation: the animation's
frames side by side (first, middle, last; a strip of stills), with one line saying that it
plays in the HTML book.  The HTML book still shows the animation; nothing in the chapters
changes.
"""

from __future__ import annotations

import base64
import hashlib
import io
import re
from pathlib import Path

from docutils import nodes
from sphinx.transforms import SphinxTransform
from sphinx.util import logging

__version__ = "1.0"

logger = logging.getLogger(__name__)

#: One frame of matplotlib's jshtml: ``frames[3] = "data:image/png;base64,...";``.
#: (its base64 is cut into lines ended by a backslash, which the decoder discards)
FRAME = re.compile(r'frames\[(\d+)\]\s*=\s*"data:image/png;base64,([A-Za-z0-9+/=\\\s]+)"')
#: How many frames the still shows, evenly spread from the first to the last.
STILLS = 3
NOTE = "Stills of the animation (first, middle and last frame); it plays in the HTML book."


def frames(html: str) -> list[bytes]:
    """The PNG frames of a matplotlib jshtml animation, in order (empty for any other HTML)."""
    found = sorted((int(k), data) for k, data in FRAME.findall(html))
    return [base64.b64decode(data) for _, data in found]


def still(pngs: list[bytes], n: int = STILLS) -> bytes:
    """``n`` frames evenly spread over ``pngs``, side by side, as one PNG."""
    import matplotlib.image as mpimg
    import numpy as np

    if not pngs:
        raise ValueError("pngs: no frame")
    picks = sorted({round(k * (len(pngs) - 1) / max(n - 1, 1)) for k in range(n)})
    images = [mpimg.imread(io.BytesIO(pngs[k]), format="png") for k in picks]
    height = max(im.shape[0] for im in images)
    images = [np.pad(im[..., :3], ((0, height - im.shape[0]), (0, 0), (0, 0)), constant_values=1.0)
              for im in images]
    gap = np.ones((height, 8, 3))
    row = np.concatenate([x for im in images for x in (im, gap)][:-1], axis=1)
    out = io.BytesIO()
    mpimg.imsave(out, row, format="png")
    return out.getvalue()


class AnimationStills(SphinxTransform):
    """Add an ``image/png`` still to every output bundle that holds a jshtml animation only."""

    default_priority = 500

    def apply(self, **kwargs) -> None:
        for bundle in list(self.document.findall(nodes.container)):
            if bundle.get("nb_element") != "mime_bundle":
                continue
            kinds = {child.get("mime_type"): child for child in bundle.children}
            if "text/html" not in kinds or "image/png" in kinds:
                continue
            html = "".join(raw.astext() for raw in kinds["text/html"].findall(nodes.raw))
            pngs = frames(html)
            if not pngs:
                continue
            data = still(pngs)
            folder = Path(self.env.mystnb_config.output_folder)
            folder.mkdir(parents=True, exist_ok=True)
            path = folder / f"still-{hashlib.sha256(data).hexdigest()[:20]}.png"
            if not path.exists():
                path.write_bytes(data)
            # Sphinx: an absolute uri is relative to the source folder, as myst-nb writes its images
            uri = "/" + Path(path.resolve()).relative_to(Path(self.env.srcdir).resolve()).as_posix()
            container = nodes.container(mime_type="image/png")
            container += nodes.image(uri=uri, alt=NOTE)
            container += nodes.paragraph(text=NOTE)
            bundle += container


def setup(app):
    app.add_transform(AnimationStills)
    return {"version": __version__, "parallel_read_safe": True, "parallel_write_safe": True}
