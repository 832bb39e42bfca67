"""PNG plots of a run's main channels (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from oopdrake.bag.layout import FULL_VOLUME_FRACTION  # noqa: E402


def plot_bag(channels: pd.DataFrame, path: Path, full_volume_m3: float | None = None) -> Path:
    """Bag pressure, volume, temperature and mass flows against time."""
    t_ms = channels["time_s"] * 1e3
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    ax = axes[0, 0]
    ax.plot(t_ms, channels["bag_pressure_pa"] / 1e3)
    ax.set_ylabel("absolute pressure (kPa)")
    ax.set_title("bag pressure")
    ax = axes[0, 1]
    ax.plot(t_ms, channels["bag_volume_m3"] * 1e3, label="volume")
    if full_volume_m3:
        ax.axhline(full_volume_m3 * 1e3, ls="--", c="k", lw=0.8, label="full (straps taut)")
        ax.axhline(FULL_VOLUME_FRACTION * full_volume_m3 * 1e3, ls=":", c="k", lw=0.8,
                   label=f"{100 * FULL_VOLUME_FRACTION:.0f} % of full")
    ax.set_ylabel("volume (L)")
    ax.set_title("bag volume")
    ax.legend(loc="lower right", fontsize=8)
    ax = axes[1, 0]
    ax.plot(t_ms, channels["bag_temperature_k"])
    ax.set_ylabel("temperature (K)")
    ax.set_xlabel("time (ms)")
    ax.set_title("gas temperature")
    ax = axes[1, 1]
    ax.plot(t_ms, channels["bag_mass_flow_in_kg_per_s"] * 1e3, label="inflator in")
    ax.plot(t_ms, channels["bag_mass_flow_out_kg_per_s"] * 1e3, label="fabric/vents out")
    ax.set_ylabel("mass flow (g/s)")
    ax.set_xlabel("time (ms)")
    ax.set_title("mass flows")
    ax.legend(fontsize=8)
    for a in axes.flat:
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_dummy(channels: pd.DataFrame, out_dir: Path, fire_time_s: float = 0.0) -> list[Path]:
    """Head acceleration, neck forces and moments, and deflections of a dummy run (PNGs)."""
    t_ms = (channels["time_s"] - fire_time_s) * 1e3
    paths = []
    fig, ax = plt.subplots(figsize=(8, 4))
    for axis in "xyz":
        ax.plot(t_ms, channels[f"head_a{axis}_g"], label=f"a{axis}")
    resultant = (channels["head_ax_g"] ** 2 + channels["head_ay_g"] ** 2
                 + channels["head_az_g"] ** 2) ** 0.5
    ax.plot(t_ms, resultant, "k", lw=1.5, label="resultant")
    ax.set_xlabel("time after firing (ms)")
    ax.set_ylabel("head CG acceleration (g, unfiltered)")
    ax.set_title("head acceleration (SAE J211 axes)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    paths.append(out_dir / "head.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    for col, level in enumerate(("upper", "lower")):
        for comp in ("fx", "fy", "fz"):
            axes[0, col].plot(t_ms, channels[f"{level}_neck_{comp}_n"], label=comp.upper())
        for comp in ("mx", "my", "mz"):
            axes[1, col].plot(t_ms, channels[f"{level}_neck_{comp}_nm"], label=comp.upper())
        axes[0, col].set_title(f"{level} neck forces (N; Fz > 0 tension)")
        axes[1, col].set_title(f"{level} neck moments (N·m; My > 0 flexion)")
        axes[1, col].set_xlabel("time after firing (ms)")
        for a in axes[:, col]:
            a.legend(fontsize=8)
            a.grid(alpha=0.3)
    fig.tight_layout()
    paths.append(out_dir / "neck.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

    deflections = [c for c in channels.columns if c.endswith("_deflection_m")]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for c in deflections:
        name = c[: -len("_deflection_m")]
        a1.plot(t_ms, channels[c] * 1e3, label=name)
        a2.plot(t_ms, channels[f"{name}_deflection_velocity_mps"], label=name)
    a1.set_ylabel("deflection (mm, + = compression)")
    a2.set_ylabel("deflection rate (m/s)")
    for a in (a1, a2):
        a.set_xlabel("time after firing (ms)")
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
    fig.tight_layout()
    paths.append(out_dir / "deflections.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths
