"""Geometry of the panel membrane: volume, fabric area and moving mass from panel travel.

The bag is modelled as a grid of ``rows × cols`` equal rectangular panels on the module face
(the footprint, width × height, in the module frame's x–y plane). Each panel translates along
the module's +z axis (the deployment axis); its travel ``q_i`` (m) is the local depth of the bag.
The inflated shape is the union of the prismatic columns under the panels, so

  volume       V = a·b·Σ q_i                        (a × b = one panel)
  fabric area  A = Σ (face of each panel) + Σ (exposed side walls)
               side walls: q_i·edge on the footprint boundary, |q_i − q_j|·edge between neighbours.
The rear wall of the bag lies on the module and is counted as blocked (it cannot leak).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from oopdrake.errors import UserError

#: A bag counts as full once its volume reaches this fraction of its full (straps taut) volume.
FULL_VOLUME_FRACTION = 0.95
#: Full volume of the study's bag with the nominal 18 cm straps (docs/study.md §3), m³.
STUDY_FULL_VOLUME_M3 = 3.44e-3
#: Nominal strap length of the study (docs/study.md §3), m.
STUDY_NOMINAL_STRAP_M = 0.18
#: Footprint width (module x, fore–aft in a seat), m. Assumption: a torso bag is wider than
#: tall over its footprint; 16 cm with the height below gives the study's 3.44 L at 18 cm.
DEFAULT_FOOTPRINT_WIDTH_M = 0.16
#: Footprint height chosen so that width × height × 0.18 m = 3.44 L (issue 2 requirement).
DEFAULT_FOOTPRINT_HEIGHT_M = STUDY_FULL_VOLUME_M3 / (STUDY_NOMINAL_STRAP_M
                                                     * DEFAULT_FOOTPRINT_WIDTH_M)
#: Radius of curvature of the pressurised face, m, whose Laplace tension T = Δp·R couples the
#: panels (assumption, see models/README.md: between half the 4 cm strap pitch and the face's
#: half height; 3 cm is 1.5 panels of the default grid).
DEFAULT_FACE_TENSION_RADIUS_M = 0.03


@dataclass(frozen=True)
class BagLayout:
    """Panel grid and strap geometry of one bag (lengths in m)."""

    #: Panel grid (the scenario's default: square 1.2 cm panels on the study's footprint).
    rows: int = 10
    cols: int = 13
    width_m: float = DEFAULT_FOOTPRINT_WIDTH_M
    height_m: float = DEFAULT_FOOTPRINT_HEIGHT_M
    strap_length_m: float = STUDY_NOMINAL_STRAP_M
    #: Depth of the folded bag before firing (assumption: a folded side bag pack is ~5 mm of
    #: trapped air over its footprint; it only sets the initial air mass and volume).
    initial_depth_m: float = 0.005
    #: Smallest travel a panel can be pushed back to (the folded pack itself), m.
    min_depth_m: float = 0.002

    def __post_init__(self) -> None:
        if self.rows < 1 or self.cols < 1:
            raise UserError(f"airbag panel grid {self.rows}×{self.cols}: rows and cols must be ≥ 1")
        for name in ("width_m", "height_m", "strap_length_m", "initial_depth_m", "min_depth_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise UserError(f"airbag.{name} = {value} must be finite and > 0")
        if not self.min_depth_m <= self.initial_depth_m < self.strap_length_m:
            raise UserError(
                f"airbag depths must satisfy min_depth_m ≤ initial_depth_m < strap_length_m, got "
                f"{self.min_depth_m}, {self.initial_depth_m}, {self.strap_length_m}")

    @property
    def n_panels(self) -> int:
        """Number of panels."""
        return self.rows * self.cols

    @property
    def panel_width_m(self) -> float:
        """Panel size along module x."""
        return self.width_m / self.cols

    @property
    def panel_height_m(self) -> float:
        """Panel size along module y."""
        return self.height_m / self.rows

    @property
    def panel_area_m2(self) -> float:
        """Face area of one panel."""
        return self.panel_width_m * self.panel_height_m

    @property
    def footprint_area_m2(self) -> float:
        """Area of the module face covered by the bag."""
        return self.width_m * self.height_m

    @property
    def full_volume_m3(self) -> float:
        """Volume with every strap just taut (unstretched)."""
        return self.footprint_area_m2 * self.strap_length_m

    def panel_centres_m(self) -> np.ndarray:
        """(n, 2) panel-centre coordinates in the module x–y plane, row-major from −x, −y."""
        xs = (np.arange(self.cols) + 0.5) * self.panel_width_m - 0.5 * self.width_m
        ys = (np.arange(self.rows) + 0.5) * self.panel_height_m - 0.5 * self.height_m
        return np.array([(x, y) for y in ys for x in xs])

    @cached_property
    def _edges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Boundary edge length per panel, and neighbour pairs (i, j) with shared edge length."""
        return (self._boundary_edge_length_m(), *self._neighbour_pairs())

    def _boundary_edge_length_m(self) -> np.ndarray:
        """Length of each panel's edges that lie on the footprint boundary."""
        panel, edge, _ = self.boundary_segments()
        lengths = np.zeros(self.n_panels)
        np.add.at(lengths, panel, edge)
        return lengths

    def _neighbour_pairs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Index pairs (i, j) of adjacent panels and the shared edge length."""
        ii, jj, ll = [], [], []
        for r in range(self.rows):
            for c in range(self.cols):
                i = r * self.cols + c
                if c + 1 < self.cols:
                    ii.append(i)
                    jj.append(i + 1)
                    ll.append(self.panel_height_m)
                if r + 1 < self.rows:
                    ii.append(i)
                    jj.append(i + self.cols)
                    ll.append(self.panel_width_m)
        return np.array(ii, dtype=int), np.array(jj, dtype=int), np.array(ll)

    def boundary_segments(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The footprint boundary as segments, one per boundary edge of each boundary panel
        (a corner panel has two): panel index, edge length (m) and the outward unit normal
        (n, 2) in the module x–y plane."""
        panel, edge, normal = [], [], []
        last_row, last_col = self.rows - 1, self.cols - 1
        for c in range(self.cols):  # bottom (−y) and top (+y) edges
            panel += [c, last_row * self.cols + c]
            edge += [self.panel_width_m] * 2
            normal += [(0.0, -1.0), (0.0, 1.0)]
        for r in range(self.rows):  # left (−x) and right (+x) edges
            panel += [r * self.cols, r * self.cols + last_col]
            edge += [self.panel_height_m] * 2
            normal += [(-1.0, 0.0), (1.0, 0.0)]
        return np.array(panel, dtype=int), np.array(edge), np.array(normal)

    def neighbour_pairs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Index pairs (i, j) of adjacent panels and their shared edge length, m."""
        _, ii, jj, ll = self._edges
        return ii, jj, ll

    def volume_m3(self, q_m: np.ndarray) -> float:
        """Bag volume for panel travels q."""
        return self.panel_area_m2 * float(np.sum(q_m))

    def dvdt_m3_per_s(self, v_mps: np.ndarray) -> float:
        """Rate of change of volume for panel velocities v."""
        return self.panel_area_m2 * float(np.sum(v_mps))

    def fabric_area_m2(self, q_m: np.ndarray) -> float:
        """Fabric area that can leak: faces plus exposed side walls (rear wall excluded)."""
        boundary, ii, jj, ll = self._edges
        q = np.asarray(q_m)
        sides = float(boundary @ q) + float(ll @ np.abs(q[ii] - q[jj]))
        return self.footprint_area_m2 + sides

    def full_fabric_area_m2(self) -> float:
        """Leaking fabric area of the bag with every strap just taut."""
        return self.fabric_area_m2(np.full(self.n_panels, self.strap_length_m))
