"""The studies `hexgait study` and `hexgait reproduce` know: a new study is one module and one line here."""

from __future__ import annotations

from hexgait.errors import HexgaitError
from hexgait.studies.paper.body_height import BodyHeight
from hexgait.studies.paper.foot_radius import FootRadius
from hexgait.studies.paper.rough import Rough
from hexgait.studies.paper.slope import Slope
from hexgait.studies.study import Study

STUDIES: dict[str, Study] = {study.name: study for study in (BodyHeight(), FootRadius(), Slope(), Rough())}


def study_named(name: str) -> Study:
    """The registered study of that name; an unknown name raises with the available ones."""
    if name not in STUDIES:
        raise HexgaitError(f"study {name!r} does not exist; available studies: {', '.join(STUDIES)}")
    return STUDIES[name]
