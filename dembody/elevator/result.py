"""The result of an elevator design (`design_elevator`): quantities with symbol, unit and
equation, one `ScoopingVariant` per W_SS source, and `DesignResult` with its dict/JSON output.
Text and figure of a result are rendered here too (`render_text`, `render_figure`), from its fields
only, not from the design calculation."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from dembody.studies.result import StudyResult

# ---------------------------------------------------------------------------------------------
# Result objects
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Quantity:
    """One line of the report: what, symbol, value, unit, equation (and a note)."""

    key: str
    name: str
    symbol: str
    value: float | str
    unit: str
    equation: str = ""
    note: str = ""

    def formatted(self) -> str:
        if isinstance(self.value, str):
            return self.value
        if self.value == 0:
            return "0"
        return f"{self.value:.5g}"

    def to_dict(self) -> dict:
        return {"name": self.name, "symbol": self.symbol, "value": self.value, "unit": self.unit,
                "equation": self.equation, "note": self.note}


@dataclass
class ScoopingVariant:
    """Scooping resistance from one W_SS source, and the belt forces and power that follow."""

    name: str            # "eq28", "eq34", "simulated", "eq26", "none"
    label: str           # column title in the report
    source: str          # where W_SS came from
    short: str = ""      # short label for the figure
    quantities: list[Quantity] = field(default_factory=list)
    profile: dict = field(default_factory=dict)   # strand tensions for the plot

    def value(self, key: str) -> float:
        for q in self.quantities:
            if q.key == key:
                return q.value
        raise KeyError(key)

    def has(self, key: str) -> bool:
        return any(q.key == key for q in self.quantities)


@dataclass
class DesignResult(StudyResult):
    """Everything `design_elevator` computed, with text, JSON and figure output (`save`: result.json
    and design.png)."""

    plot_file = "design.png"

    inputs: list[Quantity]
    results: list[Quantity]
    variants: list[ScoopingVariant]
    design_basis: str
    notes: list[str]
    curves: dict
    simulated: dict | None
    belt_speed: float
    axis_distance: float
    title: str = ""

    # --- access -----------------------------------------------------------------------------
    def value(self, key: str) -> float:
        """A common result (or input) by key, e.g. "mass_flow"."""
        for q in (*self.results, *self.inputs):
            if q.key == key:
                return q.value
        raise KeyError(key)

    def variant(self, name: str) -> ScoopingVariant:
        for v in self.variants:
            if v.name == name:
                return v
        raise KeyError(f"no scooping variant {name!r}; have {[v.name for v in self.variants]}")

    @property
    def primary(self) -> ScoopingVariant:
        """The variant that sizes belt and drive (`design_basis`)."""
        return self.variant(self.design_basis)

    # --- output -----------------------------------------------------------------------------
    def to_dict(self) -> dict:
        from dembody._version import __version__

        return {
            "format": "dembody.elevator-design/1",
            "dembody_version": __version__,
            "title": self.title,
            "design_basis": self.design_basis,
            "inputs": {q.key: q.to_dict() for q in self.inputs},
            "results": {q.key: q.to_dict() for q in self.results},
            "scooping_variants": {v.name: {"label": v.label, "short": v.short, "source": v.source,
                                           "quantities": {q.key: q.to_dict() for q in v.quantities}}
                                  for v in self.variants},
            "curves": self.curves,
            "simulated_wss": self.simulated,
            "notes": self.notes,
        }

    def to_json(self, indent: int = 2) -> str:
        return json.dumps(self.to_dict(), indent=indent, ensure_ascii=False)

    def to_text(self) -> str:
        """The report as a text table (`render_text`)."""
        return render_text(self)

    def plot(self, path: str | Path) -> Path:
        """One-page figure: strand tensions along the elevator and the power split. Returns path."""
        return render_figure(self, Path(path))


# ---------------------------------------------------------------------------------------------
# Rendering
# ---------------------------------------------------------------------------------------------

_COLS = (("quantity", 44), ("symbol", 18), ("value", 12), ("unit", 8), ("equation", 14))


def _row(cells: list[str], widths: list[int]) -> str:
    return "  ".join(c.ljust(w) if i != 2 else c.rjust(w)
                     for i, (c, w) in enumerate(zip(cells, widths))).rstrip()


def _table(quantities: list[Quantity], with_note: bool = True) -> list[str]:
    widths = [w for _, w in _COLS]
    head = [n for n, _ in _COLS] + (["note"] if with_note else [])
    lines = [_row(head, widths + [0]), "-" * (sum(widths) + 2 * len(widths) + (20 if with_note else 0))]
    for q in quantities:
        cells = [q.name, q.symbol, q.formatted(), q.unit, q.equation] + ([q.note] if with_note else [])
        lines.append(_row(cells, widths + [0]))
    return lines


def render_text(r: DesignResult) -> str:
    """Report as plain text: inputs, common results, and one column per scooping variant."""
    out = ["dembody elevator design - standard hand methods (VDI 2324, Beumer-Wehmeier, Dilefeld)",
           "Equation numbers: dissertation section 2.2.3 (docs/reference_dissertation.md section 9). SI units.",
           ""]
    if r.title:
        out[1:1] = [f"Case: {r.title}"]
    out += ["INPUTS"]
    out += _table(r.inputs)
    out += ["", "RESULTS"]
    out += _table(r.results)
    out += ["", f"SCOOPING RESISTANCE, BELT FORCES, DRIVE POWER  (design basis: {r.primary.label})"]
    keys: list[str] = []
    meta: dict[str, Quantity] = {}
    for v in r.variants:
        for q in v.quantities:
            if q.key not in meta:
                keys.append(q.key)
                meta[q.key] = q
    w = [40, 18, 6, 14]
    vw = max(16, *(len(v.label) for v in r.variants))
    head = "  ".join(["quantity".ljust(w[0]), "symbol".ljust(w[1]), "unit".ljust(w[2]),
                      "equation".ljust(w[3])] + [v.label.rjust(vw) for v in r.variants])
    out += [head, "-" * len(head)]
    for k in keys:
        q0 = meta[k]
        vals = []
        for v in r.variants:
            q = next((q for q in v.quantities if q.key == k), None)
            vals.append((q.formatted() if q is not None else "-").rjust(vw))
        eq = q0.equation if k != "F_WS" else "Eq. 28 / 34"
        out.append("  ".join([q0.name.ljust(w[0]), q0.symbol.ljust(w[1]), q0.unit.ljust(w[2]),
                              eq.ljust(w[3])] + vals))
    out += ["", "W_SS sources:"]
    for v in r.variants:
        out.append(f"  {v.label}: {v.source}")
    if r.notes:
        out += ["", "NOTES"]
        out += [f"- {n}" for n in r.notes]
    return "\n".join(out) + "\n"


def render_figure(r: DesignResult, path: Path) -> Path:
    """One page: strand tensions over the height, power split per variant, key numbers."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.patches
    import matplotlib.pyplot as plt
    import numpy as np

    h = r.axis_distance
    z = np.array([0.0, h])
    fig = plt.figure(figsize=(11.69, 8.27))  # A4 landscape
    gs = fig.add_gridspec(2, 2, height_ratios=[3.2, 1.0], width_ratios=[1.25, 1.0],
                          hspace=0.32, wspace=0.28, left=0.07, right=0.97, top=0.90, bottom=0.08)
    ax_f = fig.add_subplot(gs[0, 0])
    ax_p = fig.add_subplot(gs[0, 1])
    ax_t = fig.add_subplot(gs[1, :])
    fig.suptitle((f"{r.title}\n" if r.title else "")
                 + "Bucket elevator design by VDI 2324 / Beumer-Wehmeier / Dilefeld "
                 f"(h = {h:g} m, v = {r.belt_speed:g} m/s, design basis: {r.primary.label})",
                 fontsize=11)

    # --- forces along the elevator ------------------------------------------------------
    from matplotlib.lines import Line2D

    prim = r.primary
    colors = {"eq28": "tab:blue", "eq34": "tab:green", "simulated": "tab:red", "eq26": "tab:purple",
              "none": "tab:gray"}
    handles = []
    for v in r.variants:
        pr = v.profile
        c = colors.get(v.name, "k")
        main = v is prim
        lw = 2.2 if main else 1.1
        ax_f.plot(pr["loaded_boot_mean"] + pr["loaded_slope"] * z, z, color=c, lw=lw)
        ax_f.plot(pr["return_boot_mean"] + pr["return_slope"] * z, z, color=c, lw=lw, ls="--")
        ax_f.plot([pr["F1max"]], [h], marker="v", ms=9, color=c, ls="none")
        handles.append(Line2D([], [], color=c, lw=lw, marker="v",
                              label=f"{v.short}: F1max = {pr['F1max']:.4g} N, F_WS = "
                                    f"{v.value('F_WS'):.4g} N"))
    pr = prim.profile
    c = colors.get(prim.name, "k")
    # scooping swings between 0 and 2 F_WS (Eq. 11-13): band from no scooping to the peak
    ax_f.fill_betweenx(z, pr["F_Sp"] + pr["loaded_slope"] * z,
                       pr["loaded_boot_peak"] + pr["loaded_slope"] * z, color=c, alpha=0.15)
    ax_f.fill_betweenx(z, pr["return_boot_peak"] + pr["return_slope"] * z,
                       pr["F_Sp"] + pr["return_slope"] * z, color=c, alpha=0.08)
    handles += [Line2D([], [], color="k", lw=1.5, label="loaded strand (mean scooping F_WS)"),
                Line2D([], [], color="k", lw=1.5, ls="--", label="return strand"),
                matplotlib.patches.Patch(color=c, alpha=0.2,
                                         label=f"{prim.short}: scooping between 0 and 2 F_WS")]
    ax_f.axvline(pr["F_Sp"], color="k", lw=0.8, ls=":")
    ax_f.text(pr["F_Sp"], 0.02 * h, " F_Sp", fontsize=8, va="bottom")
    ax_f.text(0.98, 0.03, "triangles: F1max = F_WSt + F_WS + F_Wf + F_WU + F_Sp + F_R\n"
                          "where the loaded strand runs onto the drive drum (Eq. 11)",
              transform=ax_f.transAxes, ha="right", va="bottom", fontsize=7.5, color="0.25")
    ax_f.set_xlabel("belt tension [N]")
    ax_f.set_ylabel("height above tail drum axis z [m]")
    ax_f.set_title("Forces along the elevator (Eq. 11-22)", fontsize=11)
    ax_f.set_ylim(-0.05 * h, 1.1 * h)
    ax_f.grid(alpha=0.3)
    ax_f.legend(handles=handles, fontsize=7.5, loc="upper left", framealpha=0.9)

    # --- power split ----------------------------------------------------------------------
    parts = [("P_lift", "lifting the bulk  F_F v", "tab:blue"),
             ("P_scoop", "scooping  F_WS v", "tab:orange"),
             ("P_traction_losses", "belt/chain losses  (F_Wf+F_WU+F_R) v", "tab:olive"),
             ("P_drive_losses", "drive losses  (1-eta_ges) P", "tab:gray")]
    x = np.arange(len(r.variants))
    bottom = np.zeros(len(r.variants))
    p_max = max(1.0, max(v.value("P") for v in r.variants))
    for key, lab, c in parts:
        vals = np.array([v.value(key) for v in r.variants])
        ax_p.bar(x, vals, bottom=bottom, color=c, label=lab, width=0.6)
        for i, (b0, val) in enumerate(zip(bottom, vals)):
            if val > 0.04 * p_max:
                ax_p.text(i, b0 + val / 2, f"{val:.0f} W", ha="center", va="center", fontsize=8)
        bottom += vals
    for i, v in enumerate(r.variants):
        ax_p.text(i, v.value("P") + 0.01 * p_max, f"P = {v.value('P'):.0f} W", ha="center",
                  va="bottom", fontsize=9, weight="bold")
    ax_p.set_xticks(x, [v.short.replace(" ", "\n", 1) for v in r.variants], fontsize=8)
    ax_p.set_ylabel("drive power [W]")
    ax_p.set_title("Drive power split (Eq. 30-31)", fontsize=11)
    ax_p.set_ylim(0, 1.45 * p_max)
    ax_p.legend(fontsize=7.5, loc="upper left", ncol=2, framealpha=0.9)
    ax_p.grid(axis="y", alpha=0.3)

    # --- key numbers ----------------------------------------------------------------------
    ax_t.axis("off")
    keys = ["mass_flow", "fill_mass", "froude_squared", "pole_height", "discharge", "rT_over_ra",
            "theta", "sequence_time"]
    common = [q for q in r.results if q.key in keys]
    cells = [[q.symbol or q.name, q.formatted(), q.unit, q.equation] for q in common]
    vkeys = ["W_SS", "F_WS", "F1max", "F_U", "P"]
    vcells = []
    for k in vkeys:
        q0 = next((q for v in r.variants for q in v.quantities if q.key == k), None)
        if q0 is None:
            continue
        vals = [(next((q.formatted() for q in v.quantities if q.key == k), "-")) for v in r.variants]
        vcells.append([q0.symbol, q0.unit, q0.equation if k != "F_WS" else "Eq. 28/34"] + vals)
    t1 = ax_t.table(cellText=cells, colLabels=["quantity", "value", "unit", "eq."],
                    bbox=[0.0, 0.0, 0.42, 1.0], cellLoc="left", colWidths=[0.3, 0.3, 0.15, 0.25])
    nv = len(r.variants)
    t2 = ax_t.table(cellText=vcells, colLabels=["quantity", "unit", "eq."] + [v.short for v in r.variants],
                    bbox=[0.46, 0.0, 0.54, 1.0], cellLoc="left",
                    colWidths=[0.09, 0.07, 0.1] + [0.74 / nv] * nv)
    for t in (t1, t2):
        t.auto_set_font_size(False)
        t.set_fontsize(7.5)
    srcs = []
    for v in r.variants:
        t = v.source if len(v.source) <= 150 else v.source[:147] + "..."
        srcs.append(f"{v.short}: {t}")
    fig.text(0.07, 0.012, "W_SS sources - " + " | ".join(srcs), fontsize=6, color="0.3",
             wrap=True, va="bottom")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
