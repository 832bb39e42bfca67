"""Time-step and panel-count convergence of the TWG scenarios.

    python tools/convergence.py [--out docs/convergence.md] [--workers N] [--set FIELD=VALUE ...]
                                [--cache DIR]

Runs each TWG scenario with the default panel grid at time steps 2e-4, 1e-4, 5e-5 (the
default) and 2.5e-5 s, at the default step with 3 × 4, 6 × 8, 10 × 13 (the default),
12 × 16, 14 × 18 and 20 × 26 panels, with the spill's edge points 4, 2 (the default) and 1 mm
apart, with the spill's hold gate at 20, 10 (the default), 5 and 2.5 mm, with the lobes'
sections at 2, 4 (the default) and 8 Gauss points per smooth piece, and with the
occupant's flesh meshes at 2, 1 (the default), 1/2 and 1/4 times their SDF's resolution
hints (each axis with the others at their defaults), and the time steps 1e-4 to 1.25e-5 s
again at the study's severest design corner (``CORNER``: run ``a``, the strong sealed bag on
short straps), where the nominal runs' convergence says nothing of a dummy at its limits.
Prints (and writes as Markdown) the relative change of every reported metric against the
finest of each axis, and for metrics with an IARV the change in percentage points of the
IARV. Tolerances of issue 7: default settings within 5 % of the finest for peak rib/thorax
deflection, deflection rate, Nij, neck forces and VC, within 10 % for HIC; the bag's peak
pressure and the side-wall spill's peak
volume within 5 %. ``--set`` applies a scenario override to every variant
(e.g. the face tension ``airbag.face_tension_radius_m=0.03``). ``--cache DIR`` keeps each
finished variant's row there (one JSON file per variant, keyed by the git trees of the package,
models and scenarios, the config, its settings and the overrides), so an interrupted run
resumes where it stopped.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import subprocess
import sys
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ("twg_3_3_3_2_hiii3yo", "twg_3_3_3_5_hiii6yo", "twg_3_3_3_6_sid2s")
STEPS = (2e-4, 1e-4, 5e-5, 2.5e-5)
DEFAULT_STEP = 5e-5
#: The study's severest corner (scenarios/paper_doe.yaml run ``a``: A high, B low, C low), at
#: which the time step is checked again: there a 3yo's sternum reached its deflection limit at
#: 12.7 m/s, a stop the nominal runs never touch (CHANGELOG, twelfth session).
CORNER = ("airbag.mass_flow_scale=9.0", "airbag.strap_length_m=0.14",
          "airbag.fabric_permeability=0.0")
CORNER_LABEL = "A = 9, B = 0.14 m, C = 0"
#: Its time steps, finest last: one finer than the nominal axis, as a contact at a limit
#: converges more slowly with the step.
CORNER_STEPS = (1e-4, 5e-5, 2.5e-5, 1.25e-5)
GRIDS = ((3, 4), (6, 8), (10, 13), (12, 16), (14, 18), (20, 26))
DEFAULT_GRID = (10, 13)
#: The side-wall spill's own resolution: the spacing of the points along the footprint edge at
#: which it tests whether an obstacle holds the edge, m (finest last).
EDGE_SPACINGS = (4e-3, 2e-3, 1e-3)
DEFAULT_EDGE_SPACING = 2e-3
#: The side-wall lobes' sections: Gauss points per smooth piece
#: (``airbag.spill_section_points``; finest last).
SECTION_POINTS = (2, 4, 8)
DEFAULT_SECTION_POINTS = 4
#: The occupant's flesh meshes: scale on the hydroelastic resolution hints of its SDF
#: (``occupant.mesh_resolution_scale``; finest last).
MESH_SCALES = (2.0, 1.0, 0.5, 0.25)
DEFAULT_MESH_SCALE = 1.0
#: The side-wall spill's hold gate: how close the obstacle in front of an edge point must come
#: to the face edge to hold it, m (``airbag.spill_hold_gate_m``; finest last).
HOLD_GATES = (0.02, 0.01, 0.005, 0.0025)
DEFAULT_HOLD_GATE = 0.01
#: metric → tolerance of the default settings against the finest (issue 7).
TOLERANCES = {
    "thorax_deflection_mm": 0.05, "peak_rib_deflection_mm": 0.05,
    "thorax_deflection_rate_mps": 0.05, "nij": 0.05, "upper_neck_tension_n": 0.05,
    "upper_neck_compression_n": 0.05, "lower_neck_tension_n": 0.05,
    "lower_neck_compression_n": 0.05, "vc_mps": 0.05, "hic15": 0.10, "hic36": 0.10,
    "bag_peak_pressure_pa": 0.05,
    # The side-wall spill: one lobe per boundary panel edge, opened along the edge points an
    # obstacle holds, so its volume converges with the grid, the edge spacing and the step
    # (which advances the lobes).
    "bag_peak_spill_volume_m3": 0.05,
}


#: How to read the tables (measured with this tool, default 10 × 13 panels at 5e-5 s).
PANEL_GRID_NOTE = (
    "Each panel meets the occupant with a rigid one-sided plate at its face, so the bag "
    "pushes only along its axis, plus friction, as a membrane does. A rigid 2 cm box behind"
    " each face instead (the earlier contact, CHANGELOG.md): the bag's pressure (70–250 kPa"
    " above ambient) sank the boxes deep into flesh of 150–500 kPa modulus, and on the "
    "6yo's back their side walls had 2.3–3.6 times the contact area of their faces (6 × 8 "
    "and 10 × 13 panels at 1e-4 s) and pushed 1.9–2.6 kN across the axis; friction on those"
    " walls held the panels in the flesh after the bag had vented (faces still pressing at "
    "45–85 kPa), and the 6yo's upper-neck tension rose with the grid (103, 120, 142 N at 6 "
    "× 8, 10 × 13, 14 × 18). With plates `tools/contact_forces.py` finds no force beyond "
    "the friction cone and none after venting, and the runs are 2.5–5 times faster.\n\n"
    "The panel-grid error is first order on coarse grids: a panel is either blocked or "
    "free, so the occupant's outline on the bag face is resolved to one panel. Since the "
    "side-wall spill (issue 16) the bag's outline on the occupant also decides where the "
    "lobes open. First a lobe opened along the whole edge of a touched edge panel (at "
    "10 × 13 all 46 of the SID-IIs' segments, 2.84 L against 2.29 L at 20 × 26: her peak "
    "rib deflection 24.8 % off), then along the contact patch's share of the edge panel "
    "(which converged from below: the 3yo's lobes 14.9 % short at 10 × 13, its neck "
    "tensions 19.7 / 22.9 % off). Now a lobe opens along the stretch of edge in front of "
    "the obstacle, tested at points 2 mm apart whatever the grid (rays cast in closed form "
    "on the occupant's capsules and ellipsoids). With the lobes pushing through their edge "
    "panels the panel grid did not converge (the 6yo's neck tensions 8.9 / 14.6 % off 20 × 26 "
    "at 10 × 13, the SID-IIs' peak rib 7.1 %): a lobe's push reached the occupant wherever a "
    "coarse edge panel touched, and an edge was tested only while its edge panel touched "
    "anything. Since each held point's lobe follows the obstacles above it (its section "
    "integrated along the edge point's line, `airbag.spill_section_points`, its own table) "
    "and each edge point is held by its own gate, the 6yo is within 4.9 % of 20 × 26 at "
    "10 × 13 on every metric (its neck tensions converge from above: upper neck 484, 442, "
    "417, 413, 413, 402 N from 3 × 4 to 20 × 26) and the SID-IIs within 2.6 % on her ribs "
    "and rate, but not on her VC (5.7 % of 0.30 m/s), her Nij of 0.026 (8.1 %, 0.21 points), "
    "her HIC of 0.11 (8.8 %, within its 10 %) or a neck tension under 3 N; the 3yo's sternum "
    "deflection rate and VC are 7.8 / 8.3 % off (10.2 against 11.0 m/s: 10.8 points of its "
    "IARV), its other metrics within 2.2 %. The 3yo's rate rises with the grid (7.1, 8.5, "
    "10.2, 10.8, 11.1, 11.0 m/s from 3 × 4 to 20 × 26) and falls as its flesh meshes are "
    "refined (10.6, 10.2, 9.4, 9.0 m/s at × 2, × 1, × 1/2, × 1/4): the sternum's contact "
    "is resolved by both, in opposite senses.\n\n"
    "The occupant's flesh meshes do not converge at the default hints (the smallest radius, "
    "at least 10 mm): against a quarter of them the 3yo's sternum deflection rate is 13.5 % "
    "off (15.1 points of its IARV, more than any panel-grid error), its VC 15.7 %, its neck "
    "tensions 9.8 / 14.7 %; the 6yo's lower-neck tension 6.0 %; the SID-IIs' Nij 8.1 % "
    "(0.21 points) and upper-neck compression 8.0 %. Half the hints are within 5.0 % of a "
    "quarter but for the 3yo's VC (6.3 %). Twice the hints moves the 3yo's HIC by 125 %, "
    "its upper-neck tension by 74 % and its Nij by 9 %. "
    "The neck tensions also "
    "depend on the flesh modulus, an assumption (earlier 6yo trial: upper neck 79, 123, 155 N "
    "with all the dummy's moduli ×1, ×2, ×4).\n\n"
    "The lobes' sections converge: 4 Gauss points per smooth piece are within 0.2 % of 8 on "
    "every metric of the three configurations, 2 points within 4.0 % (the 3yo's "
    "lower-neck tension).\n\n"
    "The hold gate is a modelling choice, not a resolution (`models/README.md`): at 2.5 mm "
    "the 6yo's thorax deflection falls 10 % (3.2 against 3.6 mm, 0.9 points) and its rate "
    "and VC by 25 and 31 %, as points the face would cover are missed; from 5 to 20 mm its "
    "neck loads move by less than 0.5 %, its thorax deflection by 2.2 % and its rate and VC "
    "(0.75 and 0.017 m/s) by 6–8 %, the 3yo's rate by 10 % (10.1–11.1 m/s), and the "
    "SID-IIs' lobes hold 1.66–1.86 L.\n\n"
    "The default step is 5e-5 s. At 1e-4 s the nominal runs are within 5.0 % of 2.5e-5 s "
    "but on the SID-IIs' VC (5.1 %), on HIC (5.4–8.0 %, within its 10 %) and on her neck "
    "tensions of 0–2 N. No step caps the face tension since its part past the explicit "
    "step's limit pulls through implicit constraints (`oopdrake/bag/tension_constraints.py`;"
    " when it was capped at 2e-4 s, for 5–11 ms, the 6yo's peak pressure there was 8.8 % "
    "off, now 0.5 %). At the study's severest corner (run `a`) the default step is within "
    "5 % of 1.25e-5 s on every metric, the 6yo and the SID-IIs within 0.9 %; the 3yo's "
    "neck tensions are 4.2 / 4.9 % off and converge slowly (upper neck 642, 666, 683, "
    "695 N from 1e-4 to 1.25e-5 s: steps of 24, 17, 12 N, about half an order, so the "
    "limit extrapolates to ~720 N, 8 % above the default's). There the 3yo's sternum meets "
    "its elastic stop (51.0 mm), which no nominal run reaches (`models/README.md`).")


@dataclass(frozen=True)
class Axis:
    """One resolution the tool varies, the others held at their defaults."""

    #: Key of the variant's setting in a result row.
    key: str
    #: Heading of its table (after the config's name).
    title: str
    #: Its values, coarsest first, finest last.
    values: tuple
    default: object
    #: The scenario overrides that set a value.
    overrides: Callable[[object], list[str]]
    #: A value as a column label.
    label: Callable[[object], str]
    #: The design point the axis is run at (``"nominal"``: the scenario's own bag; ``"corner"``:
    #: with :data:`CORNER`).
    point: str = "nominal"

    @property
    def name(self) -> str:
        """The axis's key with its design point where that is not the nominal one."""
        return self.key if self.point == "nominal" else f"{self.key}@{self.point}"


def _lower_first(text: str) -> str:
    return text[:1].lower() + text[1:]


def _grid_name(g: tuple[int, int]) -> str:
    return f"{g[0]} × {g[1]}"


AXES = (
    Axis("dt", f"Time step ({_grid_name(DEFAULT_GRID)} panels; finest {STEPS[-1]:g} s)", STEPS,
         DEFAULT_STEP, lambda v: [f"plant.time_step={v}"], lambda v: f"{v:g} s"),
    Axis("panels", f"Panel grid ({DEFAULT_STEP:g} s; finest {_grid_name(GRIDS[-1])})", GRIDS,
         DEFAULT_GRID, lambda v: [f"airbag.panel_rows={v[0]}", f"airbag.panel_cols={v[1]}"],
         _grid_name),
    Axis("spacing", "Side-wall spill edge points (finest "
         f"{1e3 * EDGE_SPACINGS[-1]:g} mm apart)", EDGE_SPACINGS, DEFAULT_EDGE_SPACING,
         lambda v: [f"airbag.spill_edge_spacing_m={v}"], lambda v: f"{1e3 * v:g} mm"),
    Axis("gate", "Side-wall spill hold gate (how close the obstacle must come to the face "
         f"edge to hold it; finest {1e3 * HOLD_GATES[-1]:g} mm)", HOLD_GATES,
         DEFAULT_HOLD_GATE, lambda v: [f"airbag.spill_hold_gate_m={v}"],
         lambda v: f"{1e3 * v:g} mm"),
    Axis("section", "Side-wall lobe sections (Gauss points per smooth piece; finest "
         f"{SECTION_POINTS[-1]})", SECTION_POINTS, DEFAULT_SECTION_POINTS,
         lambda v: [f"airbag.spill_section_points={v}"], lambda v: f"{v}"),
    Axis("mesh", "Occupant flesh meshes (scale on the SDF's hydroelastic resolution hints, "
         f"finest × {MESH_SCALES[-1]:g})", MESH_SCALES, DEFAULT_MESH_SCALE,
         lambda v: [f"occupant.mesh_resolution_scale={v}"], lambda v: f"× {v:g}"),
    Axis("dt", f"Time step at the study's run `a` ({CORNER_LABEL}; "
         f"{_grid_name(DEFAULT_GRID)} panels; finest "
         f"{CORNER_STEPS[-1]:g} s)", CORNER_STEPS, DEFAULT_STEP,
         lambda v: [f"plant.time_step={v}"], lambda v: f"{v:g} s", point="corner"),
)
DEFAULTS = {axis.key: axis.default for axis in AXES}
#: design point → its scenario overrides.
POINTS = {"nominal": (), "corner": CORNER}


def overrides(settings: dict, extra: tuple[str, ...] = ()) -> list[str]:
    """The scenario overrides of one variant: its design point's, each setting's, then
    ``extra``."""
    axes = {axis.key: axis for axis in AXES if axis.point == "nominal"}
    return [*POINTS[settings["point"]],
            *(o for key, axis in axes.items() for o in axis.overrides(settings[key])), *extra]


def run(config: str, settings: dict, extra: tuple[str, ...] = ()) -> dict:
    """Metrics of one variant (``settings``: a value per :data:`AXES` key and its design
    ``point``; ``extra``: further scenario overrides)."""
    from oopdrake.scenario import load_scenario
    from oopdrake.simulate import run_scenario

    result = run_scenario(load_scenario(ROOT / "scenarios" / f"{config}.yaml",
                                        overrides(settings, extra)))
    return {"config": config, **settings, "status": result.status, **result.metrics}


def _cache_path(cache: Path, code_key: str, config: str, settings: dict,
                extra: tuple[str, ...]) -> Path:
    """Where one variant's row is kept: a hash of what decides its numbers."""
    key = json.dumps([code_key, config, sorted((k, repr(v)) for k, v in settings.items()),
                      list(extra)])
    return cache / f"{config}_{hashlib.sha256(key.encode()).hexdigest()[:16]}.json"


def cached_run(config: str, settings: dict, extra: tuple[str, ...], cache: Path | None,
               code_key: str) -> dict:
    """:func:`run`, read from or kept in ``cache`` (written whole or not at all)."""
    if cache is None:
        return run(config, settings, extra)
    path = _cache_path(cache, code_key, config, settings, extra)
    if path.exists():
        row = json.loads(path.read_text(encoding="utf-8"))
        return {**row, **settings}
    row = run(config, settings, extra)
    tmp = path.with_suffix(f".tmp{os.getpid()}")
    tmp.write_text(json.dumps(row, default=str), encoding="utf-8")
    tmp.replace(path)
    return row


def _code_key() -> str:
    """What the numbers depend on: the git trees of the package, the models and the scenarios
    (so a commit to the tools or the docs keeps the cache), with a mark when the work tree
    differs from them."""
    def git(*a: str) -> str:
        return subprocess.run(["git", "-C", str(ROOT), *a], capture_output=True,
                              text=True).stdout.strip()
    physics = ("oopdrake", "models", "scenarios")
    trees = git("rev-parse", *(f"HEAD:{d}" for d in physics)).replace("\n", ",")
    return trees + ("+dirty" if git("status", "--porcelain", "--", *physics) else "")


def variants() -> list[dict]:
    """The settings to run per config: the defaults at each design point, then each axis's
    other values at its point."""
    out = [{**DEFAULTS, "point": point} for point in POINTS]
    for axis in AXES:
        out += [{**DEFAULTS, axis.key: v, "point": axis.point}
                for v in axis.values if v != axis.default]
    return out


def along(rows: list[dict], axis: Axis) -> list[dict]:
    """The rows of one axis: at its design point, every other setting at its default."""
    return [r for r in rows if r["point"] == axis.point
            and all(r[k] == v for k, v in DEFAULTS.items() if k != axis.key)]


def cost(settings: dict) -> float:
    """A run's relative cost, to start the longest first."""
    return (settings["panels"][0] * settings["panels"][1] / settings["dt"]
            / min(1.0, settings["mesh"]))


def relative(a: float, ref: float) -> float:
    """|a − ref| / |ref|; 0 when both are 0, inf when only the reference is 0."""
    if a is None or ref is None or not (math.isfinite(a) and math.isfinite(ref)):
        return math.nan
    if ref == 0.0:
        return 0.0 if a == 0.0 else math.inf
    return abs(a - ref) / abs(ref)


def percent(change: float) -> str:
    """A relative change as a table cell."""
    if math.isnan(change):
        return "n/a"
    return "ref = 0" if math.isinf(change) else f"{100 * change:.1f} %"


def iarv_points(a: dict, ref: dict, metric: str) -> float:
    """|Δ %IARV| between two runs for a metric with an IARV (NaN without one)."""
    key = f"iarv_pct_{metric}"
    if key not in a or key not in ref:
        return math.nan
    return abs(a[key] - ref[key])


def capped(r: dict) -> str:
    """A column-label suffix for a variant whose face tension hit the step's stability cap."""
    seconds = r.get("bag_face_tension_capped_s", 0.0)
    return f" (tension capped {1e3 * seconds:.1f} ms)" if seconds > 0.0 else ""


def table(ref: dict, variants: list[dict], label, default: dict
          ) -> tuple[list[str], list[tuple[str, float, float]], float]:
    """Markdown rows of one comparison; the default's metrics out of tolerance (metric,
    relative change, change in IARV points, NaN without an IARV); its worst change in IARV
    points."""
    header = (["metric", "finest" + capped(ref)] + [label(r) + capped(r) for r in variants]
              + ["default Δ %IARV"])
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out, worst_points = [], 0.0
    for metric, tol in TOLERANCES.items():
        if metric not in ref:
            continue
        cells = [metric, f"{ref[metric]:.4g}"]
        points = iarv_points(default, ref, metric)
        for r in variants:
            change = relative(r.get(metric), ref[metric])
            mark = ""
            if r is default and change > tol:
                mark = " ✗"
                out.append((metric, change, points))
            cells.append(percent(change) + mark)
        if math.isfinite(points):
            worst_points = max(worst_points, points)
        cells.append("" if math.isnan(points) else f"{points:.2f}")
        lines.append("| " + " | ".join(cells) + " |")
    return lines, out, worst_points


def compare(variants: list[dict], is_finest, order, label, default: dict
            ) -> tuple[list[str], list[tuple[str, float, float]], float]:
    """:func:`table` of ``variants`` against the one ``is_finest`` picks, the others sorted by
    ``order``."""
    ref = next(r for r in variants if is_finest(r))
    return table(ref, sorted((r for r in variants if r is not ref), key=order), label, default)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "convergence.md")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                        help="scenario override for every variant (repeatable)")
    parser.add_argument("--cache", type=Path, default=None, metavar="DIR",
                        help="keep each variant's row here and reuse it (resume)")
    args = parser.parse_args()
    extra = tuple(args.set)
    if args.cache is not None:
        args.cache.mkdir(parents=True, exist_ok=True)
    code_key = _code_key()
    jobs = sorted(((c, v) for c in CONFIGS for v in variants()), key=lambda j: -cost(j[1]))
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        rows = list(pool.map(cached_run, *zip(*jobs, strict=True), [extra] * len(jobs),
                             [args.cache] * len(jobs), [code_key] * len(jobs)))
    lines = ["# Convergence of the TWG scenarios", "",
             "Produced by `python tools/convergence.py`. Each table gives the relative change "
             "of every metric against the finest setting, and for the default the change in "
             "percentage points of the metric's IARV. Default: "
             + ", ".join(f"{a.title.split(' (')[0].lower()} {a.label(a.default)}"
                         for a in AXES if a.point == "nominal")
             + ". Tolerance of the "
             "default: 5 %, HIC 10 %. At 2e-4 s the channels are sampled at 5 kHz, below the "
             "10 kHz that CFC 1000 needs, so the injury criteria are refused (n/a). A column "
             "marked \"tension capped\" held the face tension at the step's stability limit "
             "for that long (`bag_face_tension_capped_s`): its face was slacker than the "
             "pressure asks."
             + (f" Every variant with {', '.join(f'`{e}`' for e in extra)}." if extra else ""),
             ""]
    failing: dict[str, list[str]] = {axis.name: [] for axis in AXES}
    worst: dict[str, float] = {}
    for config in CONFIGS:
        mine = [r for r in rows if r["config"] == config]
        lines += [f"## {config}", ""]
        for axis in AXES:
            rows_of = along(mine, axis)
            default = next(r for r in rows_of if r[axis.key] == axis.default)
            rows_axis, out, points = compare(rows_of,
                                             lambda r, a=axis: r[a.key] == a.values[-1],
                                             lambda r, a=axis: a.values.index(r[a.key]),
                                             lambda r, a=axis: a.label(r[a.key]), default)
            failing[axis.name] += [
                f"{config} {m} {percent(c)}"
                + ("" if math.isnan(pt) else f" ({pt:.2f} points of its IARV)")
                for m, c, pt in out]
            if axis.key == "panels":
                worst[config] = points
            lines += [f"{axis.title}:", "", *rows_axis, ""]
        walls = ", ".join(" ".join(a.label(r[a.key]) for a in AXES if a.point == "nominal")
                          + ("" if r["point"] == "nominal" else f" {r['point']}")
                          + f": {r['wall_time_s']:.1f} s" for r in mine)
        keys = ", ".join(a.key for a in AXES if a.point == "nominal")
        lines += [f"Wall times ({keys}): {walls}.", ""]
    if not extra:
        lines += [PANEL_GRID_NOTE, ""]
    def verdict(key: str) -> str:
        return ("yes" if not failing[key]
                else "no (✗): " + "; ".join(failing[key]))

    for axis in AXES:
        if axis.key == "panels":
            continue
        lines.append(f"Default {_lower_first(axis.title.split(' (')[0])} within tolerance of "
                     f"the finest: {verdict(axis.name)}.")
    lines.append(f"Default panel grid within tolerance of the finest: {verdict('panels')}. "
                 "Largest change of a metric with an IARV, in points of the IARV: "
                 + ", ".join(f"{c} {p:.2f}" for c, p in worst.items()) + ".")
    text = "\n".join(lines) + "\n"
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text, encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
