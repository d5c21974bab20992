"""Maintenance segments of the monitored zone and the static track profile the env watches."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from track_env.physics.longterm import LongTermSimulation
from track_env.physics.static import StaticState
from track_env.physics.system import PassResult

__all__ = ["Segments", "TrackProfile"]


@dataclass(frozen=True)
class Segments:
    """Maintenance segments of the monitored zone (index −1: outside every segment).

    Attributes:
        edges: segment boundaries [m], ``n_segments + 1`` values along x.
        fastener_segment: segment index of each fastener.
        spring_segment: segment index of each subgrade spring.
    """

    edges: np.ndarray
    fastener_segment: np.ndarray
    spring_segment: np.ndarray

    @property
    def count(self) -> int:
        """Number of segments."""
        return len(self.edges) - 1

    @classmethod
    def over_window(cls, sim: LongTermSimulation, n_segments: int) -> Segments:
        """``n_segments`` equal segments covering the model's evaluation window."""
        lay = sim.system.layout
        w0, w1 = lay.window
        edges = np.linspace(w0, w1, n_segments + 1)
        return cls(
            edges=edges,
            fastener_segment=_assign(lay.fastener_x, edges),
            spring_segment=_assign(lay.spring_x, edges),
        )

    def any_per_segment(self, flags: np.ndarray, on: str) -> np.ndarray:
        """Whether any of ``flags`` is set in each segment, ``(count,)`` booleans.

        Args:
            flags: one boolean per fastener (``on="fastener"``) or per spring (``"spring"``).
            on: which index the flags follow.
        """
        seg = self.fastener_segment if on == "fastener" else self.spring_segment
        return np.array([np.any(flags[seg == k]) for k in range(self.count)])


def _assign(x: np.ndarray, edges: np.ndarray) -> np.ndarray:
    idx = np.searchsorted(edges, x, side="right") - 1
    idx[(x < edges[0]) | (x > edges[-1])] = -1
    return np.minimum(idx, len(edges) - 2)


@dataclass(frozen=True, eq=False)
class TrackProfile:
    """The static state of the track without the vehicle, as far as maintenance needs it.

    Attributes:
        rail_displacement: static rail displacement per fastener [m], downward positive.
        gap: gap between concrete layer and subgrade per spring [m] (≥ 0; 0 = in contact).
    """

    rail_displacement: np.ndarray
    gap: np.ndarray

    @classmethod
    def from_static(cls, static: StaticState) -> TrackProfile:
        """The profile of a solved static state."""
        return cls(static.rail_displacement, static.gap)

    @classmethod
    def from_pass(cls, result: PassResult) -> TrackProfile:
        """The static state a pass solved for its track (no vehicle) before it ran.

        A pass solves the static state of the track it runs on anyway (its envelopes carry it),
        so the environment reads it from there instead of solving it again.
        """
        env = result.envelopes
        return cls(env["static_rail_m"], env["static_gap_m"])
