"""pathreel from Python: plan a path with A*, drive the simulated Husky (or the ideal robot)
along it open or closed loop — with the built-in followers or a controller written in Python —
and render the comparison headlessly, with runs and traces as NumPy arrays.

    >>> import pathreel
    >>> scenario = pathreel.Scenario.article()
    >>> run = scenario.run(robot="ideal", mode="closed")
    >>> run.metrics["reached"]
    True

Bad input raises ValueError with the command line's message; a file that cannot be read or
written raises OSError; any other failure while working raises RuntimeError.
"""

import base64
import html
import os

import numpy as np

# Mesa's device-select layer complains about XDG_RUNTIME_DIR on headless machines and selects
# nothing pathreel uses; the command line silences it the same way.
os.environ.setdefault("NODEVICE_SELECT", "1")

from ._pathreel import Comparison as _Comparison
from ._pathreel import Plan, Run, Scenario, __version__
from ._pathreel import compare as _compare
from ._pathreel import encode_png
from ._pathreel import replay_html as _replay_html

__all__ = [
    "Scenario", "Plan", "Run", "Comparison", "Frame", "Clip", "CompareResult", "Replay", "compare",
    "replay", "__version__",
]


class Frame(np.ndarray):
    """A rendered frame: an H × W × 4 uint8 (RGBA) array that shows itself in a notebook."""

    def png(self):
        """The frame as PNG bytes, as `pathreel frame` writes them."""
        return encode_png(np.ascontiguousarray(self, dtype=np.uint8))

    def save(self, path):
        """Writes the frame to `path` as a PNG."""
        with open(path, "wb") as f:
            f.write(self.png())

    def _repr_png_(self):
        return self.png()


class Clip(dict):
    """What `Comparison.render` wrote (frames, gif, mp4, frames_dir, seconds, adapter); shows
    the MP4 in a <video> in a notebook, or the GIF."""

    def _repr_html_(self):
        if self.get("mp4"):
            data = base64.b64encode(open(self["mp4"], "rb").read()).decode()
            return f'<video controls loop autoplay muted src="data:video/mp4;base64,{data}"></video>'
        if self.get("gif"):
            data = base64.b64encode(open(self["gif"], "rb").read()).decode()
            return f'<img src="data:image/gif;base64,{data}">'
        return f"<pre>{html.escape(repr(dict(self)))}</pre>"


class Comparison(_Comparison):
    """Runs side by side as `pathreel render` draws them: `Comparison(runs, layout=None,
    width=None, height=None)`. `frame(t)` is the frame at sim time t as a `Frame`;
    `render(out, fps=30, speed=5, mp4="auto", gif=True, frames=True)` writes the clip."""

    def frame(self, t):
        return super().frame(float(t)).view(Frame)

    def render(self, out, fps=30, speed=5, mp4="auto", gif=True, frames=True):
        return Clip(super().render(os.fspath(out), float(fps), float(speed), mp4, gif, frames))


class CompareResult(dict):
    """The FLIP comparison of two images: `matches`, `mean`, `at_percentile`, `max`,
    `differing_pixels`, and `diff` (the error map, H × W × 3 uint8). Also attributes."""

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None


class Replay:
    """The replay player of some runs (`pathreel replay`'s page): shows itself in a notebook
    (the page in a frame), `html` is the page, `save(path)` writes it as one file."""

    def __init__(self, page):
        self.html = page

    def save(self, path):
        """Writes the page to `path`: one self-contained HTML file."""
        with open(path, "w", encoding="utf-8") as f:
            f.write(self.html)

    def _repr_html_(self):
        return (
            '<iframe style="width: 100%; height: 760px; border: 0" '
            f'srcdoc="{html.escape(self.html, quote=True)}"></iframe>'
        )

    def __repr__(self):
        return f"<pathreel.Replay: {len(self.html) / 1e6:.2f} MB of HTML>"


def replay(runs, fps=30.0, max_mb=20.0):
    """The replay player of `runs` (a list of Run objects, or a Scenario for its [[runs]]):
    every run in 3D, on the map and in plots from one slider; shows itself in a notebook."""
    if isinstance(runs, Scenario):
        runs = runs.runs()
    return Replay(_replay_html(list(runs), fps, max_mb))


def compare(expected, actual, **tolerances):
    """Compares two images (paths or uint8 arrays) with the FLIP perceptual metric, as
    `pathreel compare`; tolerances `mean`, `percentile`, `percentile_max`."""
    expected = os.fspath(expected) if isinstance(expected, os.PathLike) else expected
    actual = os.fspath(actual) if isinstance(actual, os.PathLike) else actual
    return CompareResult(_compare(expected, actual, **tolerances))


def _to_pandas(self):
    """The trace as a pandas DataFrame (pandas must be installed)."""
    try:
        import pandas
    except ImportError as e:
        raise ImportError("Run.to_pandas needs pandas: pip install pandas") from e
    return pandas.DataFrame(self.trace)


Run.to_pandas = _to_pandas
