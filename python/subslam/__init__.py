"""subslam: monocular visual SLAM on a submap pose graph.

A thin layer over the C++ library: the System, the pose-graph solver, maps and the
evaluation. Images are numpy uint8 arrays (H×W gray or H×W×3 BGR), poses SE3 objects or N×8
arrays [t, tx, ty, tz, qx, qy, qz, qw] (the rows of a TUM trajectory file). See docs/python.md.
"""

import os as _os

from ._subslam import *  # noqa: F401,F403
from ._subslam import Sequence, Vocabulary, __version__  # noqa: F401

_packaged_vocabulary = _os.path.join(_os.path.dirname(__file__), "data", "orb_k10_l5.ssvoc")
_search_default_vocabulary = Vocabulary.default_path


def _default_vocabulary_path():
    """The vocabulary the project ships: $SUBSLAM_VOCABULARY when set, else the copy installed
    with this package, else the C++ search (the source tree's data/ folder)."""
    if not _os.environ.get("SUBSLAM_VOCABULARY") and _os.path.isfile(_packaged_vocabulary):
        return _packaged_vocabulary
    return str(_search_default_vocabulary())


Vocabulary.default_path = staticmethod(_default_vocabulary_path)


def _iterate_sequence(self):
    """(timestamp, image) for every frame, decoded one at a time."""
    for index in range(len(self)):
        yield self[index]


Sequence.__iter__ = _iterate_sequence
