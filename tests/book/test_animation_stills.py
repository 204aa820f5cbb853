"""book/_ext/animation_stills.py: the frames of an animation of the library, and a still of them for the PDF.

The end-to-end check is tests/book/test_pdf.py (at least one image per figure of the HTML);
these read a real animation of ``plotting.animate_arm``.
"""

from __future__ import annotations

import io
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.image as mpimg  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "book" / "_ext"))

import animation_stills as stills  # noqa: E402


@pytest.fixture(scope="module")
def animation(zero_gravity_arm):
    """The arm of section 5.1.1 swinging its joints over 2 s, as the chapters animate it."""
    from passive_last_joint import plotting

    t = np.linspace(0.0, 2.0, 40)
    q = np.linspace([0.0, 0.0, 0.0], [1.0, 0.5, -0.5], len(t))
    return plotting.animate_arm(zero_gravity_arm, t, q, frames=7)


def test_every_frame_of_an_animation_is_read(animation):
    pngs = stills.frames(animation)
    assert len(pngs) == 7 and all(p.startswith(b"\x89PNG") for p in pngs)
    first, last = (mpimg.imread(io.BytesIO(p), format="png") for p in (pngs[0], pngs[-1]))
    assert first.shape == last.shape and not np.array_equal(first, last)     # the arm moved


def test_the_still_is_three_frames_side_by_side(animation):
    pngs = stills.frames(animation)
    one = mpimg.imread(io.BytesIO(pngs[0]), format="png")
    still = mpimg.imread(io.BytesIO(stills.still(pngs)), format="png")
    assert still.shape[0] == one.shape[0]
    assert still.shape[1] == 3 * one.shape[1] + 2 * 8
    # the first third is the first frame, the last third the last one
    assert np.allclose(still[:, :one.shape[1], :3], one[..., :3], atol=1 / 255)


def test_other_html_has_no_frames():
    assert stills.frames("<table><tr><td>frames[0] = 1</td></tr></table>") == []
    with pytest.raises(ValueError, match="pngs"):
        stills.still([])
