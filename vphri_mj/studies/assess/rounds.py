"""Which round of ``vphri assess`` decides each segment's highest safe scale in each case.

A segment's highest safe scale in a case is first searched with the other segments at the scenario's own
scales (round "search", assess.search_segment). Where the recommendation's re-run is not safe, the segments it
made contact in are searched again with the others at their recommended scales (round "refinement k",
assess.refine). A refinement that finds a lower scale (or no safe one) than the value so far replaces it: the
value, its TCP speed, the bound that limits it and the search's summary are then that refinement's, and
``decided_by`` names it. A refinement that finds the same or a higher scale changes nothing (the earlier
round's bound still limits the value), and one whose runs never reach the segment, or touch no body part in it,
has no say (as in the first round, Search.not_reached, Search.exercised). The recommendation is the lowest
decided value over the cases (assessment.recommend of the deciding searches). The first round's own value is
kept in the outputs only labelled as such (``rounds``, ``first_round_highest_safe_scale``).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from .assessment import NOT_EXERCISED, CaseSegment, Round, Search
from .search import Status

#: The label of the first round; a refinement's is REFINEMENT.format(k) (k = 1, 2, ...).
SEARCH, REFINEMENT = "search", "refinement {}"


def _key(s: Search) -> float:
    """The order in which a round's answer lowers a value: no safe scale lowest, not reached or not exercised (it
    touched no body part in the segment: nothing tested) no say."""
    if s.not_reached or s.status == NOT_EXERCISED:
        return math.inf
    return -math.inf if s.result.status is Status.NONE_SAFE else float(s.result.safe_scale)


def decide(first: list[Search], refined) -> list[tuple[str, Search]]:
    """Per search of the first round (in its order): (the label of the round that decides its value, that
    round's search). `refined`: (round k, the other segments' scales, Search) of every refinement, in order."""
    out = []
    for s in first:
        label, best = SEARCH, s
        for k, _, r in refined:
            if r.case == s.case and r.segment == s.segment and _key(r) < _key(best):
                label, best = REFINEMENT.format(k), r
        out.append((label, best))
    return out


def case_segment(first: Search, refined, base: tuple[float, ...],
                 tcp: Callable[[Search], float | None]) -> CaseSegment:
    """One segment in one case: the first round's search (the others at `base`) and every refinement of it
    (`refined` as in ``decide``), each with its TCP speed (`tcp` of its search), and the round that decides."""
    label, _ = decide([first], refined)[0]
    rounds = [Round(SEARCH, tuple(base), first, tcp(first))]
    rounds += [Round(REFINEMENT.format(k), tuple(others), r, tcp(r)) for k, others, r in refined
               if r.case == first.case and r.segment == first.segment]
    return CaseSegment(first.case, first.segment, tuple(rounds), label)
