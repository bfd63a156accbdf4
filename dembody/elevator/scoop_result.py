"""The result of a scooping run (`dembody.elevator.scoop`): measures, balances, the comparison with
Table 5-3, the figures (F_S(s) and W_S(s) of a bucket with the quadrants, Figs. 5-27 / 5-29; the
boot's masses over time; a section of the boot coloured by grain speed, Figs. 5-25 / 5-26 / 5-28)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from dembody.studies.result import StudyResult

TIMESERIES_COLUMNS = ("time_s", "fed_kg", "resting_kg", "carried_out_kg", "removed_elsewhere_kg", "particles")


@dataclass
class ScoopResult(StudyResult):
    """One scooping case (SI). `scooping`: `ScoopingResult.to_dict()` (per-bucket measures, means,
    steady state) or None when no bucket pass finished; `table_5_3`: the dissertation's row and our
    ratios (4.22 m/s cases); `curves_*`: every measured pass's F_S(s) and W_S(s), concatenated with
    `curve_offsets` (the arrays go to curves.npz)."""

    plot_file: ClassVar[str] = "scooping.png"
    array_file: ClassVar[str] = "curves.npz"
    array_fields: ClassVar[tuple[str, ...]] = ("curve_offsets", "curve_s_m", "curve_resistance_n",
                                               "curve_work_s_m", "curve_work_j", "work_offsets")

    label: str
    spec: dict
    boot: dict
    coarse_grain: dict
    time_step_s: float
    time_step_check: str
    simulated_time_s: float
    wall_seconds: float
    steps: int
    particles_final: int
    particles_peak: int
    particle_steps_per_s: float
    stopped: str
    completed: bool
    scooping: dict | None
    passes: list
    mass_balance: dict
    carried_rate: dict | None
    feed: dict
    table_5_3: dict | None
    timeseries: dict
    boundaries_m: list
    boot_fill: dict = field(default_factory=dict)
    case: object = field(default=None, repr=False)
    curve_offsets: np.ndarray = field(default_factory=lambda: np.zeros(1, np.int64), repr=False)
    curve_s_m: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    curve_resistance_n: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    work_offsets: np.ndarray = field(default_factory=lambda: np.zeros(1, np.int64), repr=False)
    curve_work_s_m: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    curve_work_j: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)

    def curve(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(s [m], F_S [N], s [m], W_S [J]) of measured pass k (negative counts from the end)."""
        n = len(self.curve_offsets) - 1
        if not -n <= k < n:
            raise IndexError(f"pass {k} is not measured; allowed: {-n} ... {n - 1}")
        k %= n
        a, b = self.curve_offsets[k], self.curve_offsets[k + 1]
        c, d = self.work_offsets[k], self.work_offsets[k + 1]
        return self.curve_s_m[a:b], self.curve_resistance_n[a:b], self.curve_work_s_m[c:d], self.curve_work_j[c:d]

    def summary(self) -> dict:
        """The few numbers of the case (the row of the table of all cases)."""
        return summary_of_dict(self.to_dict())

    # ------------------------------------------------------------------ figures
    def plot(self, path: str | Path) -> Path:
        """F_S(s) and W_S(s) of the last measured bucket with the quadrants (Figs. 5-27 / 5-29), the
        work and carried mass of every pass, and the boot's masses over time."""
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(2, 2, figsize=(12, 8))
        ax_f, ax_w, ax_b, ax_m = axes.ravel()
        measured = len(self.curve_offsets) - 1
        if measured:
            s, f_s, sw, w = self.curve(-1)
            bucket = self.scooping["buckets"][-1]["bucket"]
            ax_f.plot(s, f_s, lw=0.8, color="tab:blue")
            ax_w.plot(sw, w, color="tab:red")
            for ax in (ax_f, ax_w):
                for c in self.boundaries_m + [0.0]:
                    ax.axvline(c, color="0.5", ls="--", lw=0.8)
                ax.set_xlim(-0.5, 1.5)
                ax.axhline(0.0, color="k", lw=0.5)
                ax.set_xlabel("path s [m] from the bottom of the tail drum")
            qs = [-0.5] + sorted(self.boundaries_m + [0.0]) + [1.5]
            for q, (a, b) in enumerate(zip(qs[:-1], qs[1:]), start=1):
                ax_f.text(0.5 * (a + b), 1.0, f"Q{q}", transform=ax_f.get_xaxis_transform(), ha="center", va="bottom")
            ax_f.set_ylabel("scooping resistance F_S [N]")
            ax_f.set_title(f"bucket {bucket}, last measured pass (Eq. 134)", fontsize=10, pad=14)
            ax_w.set_ylabel("scooping work W_S(s) [J]")
            ws = [b["work_j"] for b in self.scooping["buckets"]]
            ms = [b["carried_mass_kg"] for b in self.scooping["buckets"]]
            ax_b.plot(range(1, len(ws) + 1), ws, "o-", ms=3, label="W_S [J]")
            ax_b.set_xlabel("measured pass (in order)")
            ax_b.set_ylabel("W_S [J]")
            ax2 = ax_b.twinx()
            ax2.plot(range(1, len(ms) + 1), ms, "s-", ms=3, color="tab:green", label="m0 [kg]")
            ax2.set_ylabel("m0 [kg]", color="tab:green")
            st = self.scooping["steady_state"]
            ax_b.set_title(f"steady: {st['steady']} (last {st['window']} vs the {st['window']} before, "
                           f"{100 * st['rel_tol']:.0f} %)", fontsize=10)
        else:
            for ax in (ax_f, ax_w, ax_b):
                ax.text(0.5, 0.5, "no bucket pass measured yet", ha="center", transform=ax.transAxes)
        ts = self.timeseries
        t = np.asarray(ts["time_s"])
        for key, label in (("fed_kg", "fed"), ("resting_kg", "resting in the boot"),
                           ("carried_out_kg", "lifted out above the removal height"), ("removed_elsewhere_kg", "removed elsewhere")):
            ax_m.plot(t, ts[key], label=label)
        ax_m.set_xlabel("time [s]")
        ax_m.set_ylabel("mass [kg]")
        ax_m.legend(fontsize=8)
        ax_m.set_title("mass balance of the boot", fontsize=10)
        fig.suptitle(f"{self.label}: {self.feed['target_kg_per_s']:.3g} kg/s, coarse grain "
                     f"{self.coarse_grain['factor']:g}, dt {self.time_step_s:.3g} s, "
                     f"{self.simulated_time_s:.2f} s simulated ({self.stopped})")
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        return Path(path)


def summary_of_dict(d: dict) -> dict:
    """The summary row of a result dict (`ScoopResult.to_dict()` or a stored result.json)."""
    sc = d.get("scooping") or {}
    st = sc.get("steady_state", {})
    return {"case": d["label"], "speed_m_per_s": d["spec"]["speed_m_per_s"], "feed": d["spec"]["feed"],
            "cohesion": d["spec"]["cohesion"], "mass_flow_kg_per_s": d["feed"]["target_kg_per_s"],
            "work_mean_j": sc.get("work_mean_j"), "lifting_resistance_mean_n": sc.get("lifting_resistance_mean_n"),
            "carried_mass_mean_kg": sc.get("carried_mass_mean_kg"), "fill_grade_mean": sc.get("fill_grade_mean"),
            "wss_mean_of_means_j_per_kg": sc.get("wss_mean_of_means_j_per_kg"),
            "buckets_measured": len(sc.get("buckets", [])), "steady": bool(st.get("steady", False)),
            "simulated_time_s": d["simulated_time_s"], "wall_seconds": d["wall_seconds"],
            "particles_peak": d["particles_peak"], "coarse_grain": d["coarse_grain"]["factor"],
            "time_step_s": d["time_step_s"], "stopped": d["stopped"], "completed": d["completed"],
            "mass_balance_ok": d["mass_balance"].get("ok"),
            "mass_balance_relative_error": d["mass_balance"].get("relative_error"),
            "boot_fill": (d.get("boot_fill") or {}).get("verdict"),
            "held_growth_share_of_feed": (d.get("boot_fill") or {}).get("share_of_feed")}


def plot_boot_section(boot, positions: np.ndarray, velocities: np.ndarray, radii: np.ndarray,
                      bucket_outlines: np.ndarray, path: str | Path, title: str = "",
                      slab_m: float | None = None) -> Path:
    """A section of the boot (x-z) with the grains of the slab |y| < slab_m (default: all) coloured
    by speed [m/s], the housing and chute lines and the bucket outlines [k, p, 2] (Figs. 5-25 / 5-26)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection

    x = np.asarray(positions)
    keep = np.ones(len(x), bool) if slab_m is None else np.abs(x[:, 1]) < slab_m
    speed = np.linalg.norm(np.asarray(velocities)[keep], axis=1)
    fig, ax = plt.subplots(figsize=(7, 9))
    for line in (boot.lower_wall, boot.upper_wall, boot.chute_floor):
        ax.plot(line[:, 0], line[:, 1], color="k", lw=1.2)
    ax.plot(boot.belt_line[:, 0], boot.belt_line[:, 1], color="0.4", lw=1.0, ls="--")
    for outline in bucket_outlines:
        closed = np.r_[outline, outline[:1]]
        ax.plot(closed[:, 0], closed[:, 1], color="tab:gray", lw=0.8)
    order = np.argsort(x[keep][:, 1])  # the front grains last
    d = 2.0 * np.asarray(radii)[keep][order]
    coll = EllipseCollection(d, d, np.zeros_like(d), units="xy", offsets=x[keep][order][:, [0, 2]],
                             transOffset=ax.transData, cmap="jet", array=speed[order], linewidths=0)
    ax.add_collection(coll)
    coll.set_clim(0.0, max(float(speed.max(initial=0.0)), 1e-3))
    fig.colorbar(coll, ax=ax, label="grain speed [m/s]", shrink=0.7)
    ax.axhline(boot.removal_height_m, color="tab:red", lw=0.8, ls=":")
    ax.text(boot.bounds()[0][0], boot.removal_height_m, " removal height", color="tab:red", va="bottom", fontsize=8)
    ax.set_aspect("equal")
    lo, hi = boot.bounds(0.03)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[2], hi[2])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


TABLE_5_3_COLUMNS = (("work_j", "W_S,bucket [J]"), ("lifting_resistance_n", "F_H [N]"), ("carried_mass_kg", "m0 [kg]"),
                     ("specific_work_j_per_kg", "W_SS,bucket [J/kg]"), ("work_mean_j", "W_S,mean [J]"),
                     ("wss_mean_j_per_kg", "W_SS,mean [J/kg]"))


def table_5_3_comparison(results: list[dict]) -> dict:
    """The 4.22 m/s cases of stored scoop results (result.json dicts) beside Table 5-3: per case our
    value, the dissertation's and the ratio of each column, F_H / eta [N] (m0 g over the fill: the
    same constant in every case if the lifting resistance is the carried weight), and the order of
    m0 and of W_SS,mean across the cases, ours against the dissertation's."""
    rows = []
    for r in results:
        table = r.get("table_5_3")
        if not table:
            continue
        sc = r.get("scooping") or {}
        eta = sc.get("fill_grade_mean")
        fh = sc.get("lifting_resistance_mean_n")
        rows.append({"case": r["label"], "feed": r["spec"]["feed"], "cohesion": r["spec"]["cohesion"],
                     "steady": bool((sc.get("steady_state") or {}).get("steady")), "simulated_time_s": r["simulated_time_s"],
                     "wall_seconds": r["wall_seconds"], "coarse_grain": r["coarse_grain"]["factor"],
                     "time_step_s": r["time_step_s"], "friction_convention": r["spec"].get("friction_convention"),
                     "boot_fill": (r.get("boot_fill") or {}).get("verdict"),
                     "dembody": table["dembody"], "dissertation": table["dissertation"], "ratio": table["ratio"],
                     "fh_over_eta_n": fh / eta if fh is not None and eta else None})

    def order(source: str, key: str) -> list[str]:
        have = [r for r in rows if r[source].get(key) is not None]
        return [r["case"] for r in sorted(have, key=lambda r: -r[source][key])]
    orders = {key: {"dembody": order("dembody", key), "dissertation": order("dissertation", key)}
              for key in ("carried_mass_kg", "wss_mean_j_per_kg")}
    for v in orders.values():
        v["same"] = v["dembody"] == v["dissertation"]
    return {"rows": rows, "order": orders,
            "note": "ours are means over the last steady (or last) 10 buckets; W_S,bucket and W_SS,bucket of the "
                    "dissertation are one bucket's; F_H / eta in N"}


def format_table_5_3(comparison: dict) -> str:
    """Markdown of `table_5_3_comparison`: ours / the dissertation's (ratio) per column."""
    head = "| case | steady | " + " | ".join(label for _, label in TABLE_5_3_COLUMNS) + " | F_H/eta [N] | boot |"
    from dembody.studies.common import table_head
    lines = table_head(head)

    def cell(r, key):
        ours, ref, ratio = r["dembody"].get(key), r["dissertation"].get(key), r["ratio"].get(key)
        if ours is None:
            return f"- / {ref:g}"
        return f"{ours:.3g} / {ref:g} ({ratio:.2f})"
    for r in comparison["rows"]:
        fe = "-" if r["fh_over_eta_n"] is None else f"{r['fh_over_eta_n']:.2f}"
        lines.append(f"| {r['case']} | {'yes' if r['steady'] else 'no'} | "
                     + " | ".join(cell(r, k) for k, _ in TABLE_5_3_COLUMNS) + f" | {fe} | {r['boot_fill'] or '-'} |")
    for key, label in (("carried_mass_kg", "m0"), ("wss_mean_j_per_kg", "W_SS,mean")):
        o = comparison["order"][key]
        lines.append(f"\n{label} from largest: ours {' > '.join(o['dembody'])}; Table 5-3 "
                     f"{' > '.join(o['dissertation'])} ({'the same order' if o['same'] else 'a different order'})")
    return "\n".join(lines)
