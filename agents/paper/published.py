"""The numbers and trends the paper itself reports, each with where it says so.

P. Bhattacharjee, P. Rakshit, I. Goswami, A. Konar, A. K. Nagar, "Multi-robot
path-planning using artificial bee colony optimization algorithm", NaBIC 2011,
pp. 219-224. Its maps are not published, so the suite sets its own numbers beside
these and compares trends (``docs/model.md``, "Experiments").
"""

from __future__ import annotations

__all__ = ["PAPER_E_RMS", "PAPER_STEPS", "PAPER_TRENDS"]

PAPER_STEPS: dict[str, dict[str, int]] = {
    "paper_o4": {"ABC": 33, "DE": 34, "PSO": 36},
    "paper_o2": {"ABC": 35, "DE": 37, "PSO": 38},
}
"""Steps to goal with 6 robots, by our map of the same obstacle count.

Source: the paper, Fig. 10 (6 robots, 4 obstacles: ABC 33, DE 34, PSO 36) and Fig. 11
(6 robots, 2 obstacles: ABC 35, DE 37, PSO 38)."""

PAPER_E_RMS: dict[str, tuple[float, float]] = {"DE": (28.584, 1091.754), "PSO": (107.323, 1136.364)}
"""The paper's E_rms of DE and PSO against ABC.

Source: the paper's discussion of Fig. 7 (ATPT against robots): the ATPT pair (28.584,
107.323) first, then the second pair it quotes (1091.754, 1136.364), whose measure our
copy of the paper does not name."""

PAPER_TRENDS: dict[str, str] = {
    "4": "faster robots cover the targets sooner",
    "5": "more robots, more to cover",
    "6a": "grows with robots",
    "6b": "grows with obstacles",
    "7": "grows with robots",
    "7 ranking": "ABC < DE < PSO",
    "8 ranking": "ABC < DE < PSO",
    "9": "ABC lowest",
}
"""The trend each figure of the paper shows, by figure (Fig. 4-9), as the paper's plots
read: AUTD against steps by speed (Fig. 4) and by robots (Fig. 5), ATPD against robots
and obstacles (Fig. 6), ATPT and ATPD by algorithm (Fig. 7-8), AUTD by algorithm
(Fig. 9)."""
