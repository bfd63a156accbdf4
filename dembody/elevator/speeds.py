"""Check of Table 5-1 (speed series of the test elevator) against Eq. 9 and Table 2-2.

For each printed row (drum speed N, belt speed v_z, Fr^2, discharge class) this recomputes
Fr^2 = v^2 / (g r_T) (Eq. 9) with the test elevator's r_T = 0.205 m, the class by Table 2-2 with
r_T/r_a = r_T/(r_T + e1), and the radii the print implies: r = v / omega (from N and v) and
r = v^2 / (g Fr^2) (from v and Fr^2). A row "matches" when Eq. 9 lands inside the rounding of the
print, allowing for the rounding of the printed v as well. Mismatches are reported, not hidden.

What the print follows (rows II-VIII; row I has too few digits): the seed text gives only Eq. 9 and
no radius or rpm conversion for Table 5-1 (section 5.2.2.1; Table 5-2 repeats the same Fr^2). The
columns are consistent among themselves with three radii, none of them a radius of the machine
(drum 0.200 m, r_T = 0.205 m, bucket tip r_a = 0.311 m):
- v = omega_N r with r = 0.2110 m (TABLE_5_1_SPEED_RADIUS_M, from row VIII: 4.22 / (2 pi 191 / 60));
- Fr^2 = v^2 / (g r) with r = 0.1871 m (TABLE_5_1_FROUDE_RADIUS_M, 4.22^2 / (9.81 * 9.701));
- Fr^2 = omega_N^2 r / g with r = 0.2379 m (TABLE_5_1_RPM_FROUDE_RADIUS_M, 9.701 * 9.81 / omega_191^2),
  the tightest of the three (0.2376 ... 0.2380 over rows II-VIII), and 0.2110^2 / 0.1871 = 0.2379.
With the test elevator's r_T = 0.205 m, Eq. 9 gives 8.855 from v = 4.22 m/s and 8.360 from N = 191.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from dembody.elevator.buckets import _half_unit, printed_test_elevator_tables
from dembody.elevator.description import ElevatorDescription
from dembody.elevator.equations import discharge_from_froude, froude_squared, tip_radius_ratio

G_TABLE = 9.81
_OMEGA_191 = 2.0 * math.pi * 191.0 / 60.0
TABLE_5_1_SPEED_RADIUS_M = 4.22 / _OMEGA_191                      # 0.21099 m: v = omega_N r
TABLE_5_1_FROUDE_RADIUS_M = 4.22 ** 2 / (G_TABLE * 9.701)         # 0.18713 m: Fr^2 = v^2 / (g r)
TABLE_5_1_RPM_FROUDE_RADIUS_M = 9.701 * G_TABLE / _OMEGA_191 ** 2  # 0.23788 m: Fr^2 = omega_N^2 r / g


@dataclass(frozen=True)
class SpeedRow:
    series: str
    drum_speed_rpm: float
    belt_speed_printed: float
    belt_speed_from_rpm: float          # 2 pi N / 60 * r_T
    froude_squared_printed: str
    froude_squared_eq9: float           # v^2 / (g r_T) with the printed v
    froude_squared_ok: bool             # within the rounding of the print (v and Fr^2)
    radius_from_rpm_m: float            # v / omega implied by the printed N and v
    radius_from_froude_m: float         # v^2 / (g Fr^2) implied by the printed v and Fr^2
    froude_squared_from_rpm: float      # omega_N^2 r_T / g: the rpm column with the drum radius r_T
    radius_from_rpm_froude_m: float     # g Fr^2 / omega_N^2 implied by the printed N and Fr^2
    discharge_printed: str
    discharge_eq9: str
    discharge_ok: bool


@dataclass(frozen=True)
class SpeedCheck:
    rows: tuple[SpeedRow, ...]
    pitch_radius_m: float
    rT_over_ra: float
    g: float

    @property
    def froude_mismatches(self) -> list[SpeedRow]:
        return [r for r in self.rows if not r.froude_squared_ok]

    @property
    def discharge_mismatches(self) -> list[SpeedRow]:
        return [r for r in self.rows if not r.discharge_ok]

    def implied_radius(self) -> tuple[float, float, float]:
        """(mean, min, max) of the radius v^2/(g Fr^2) the printed Fr^2 imply, rows II-VIII
        (row I's v = 0.27 has too few digits to say much)."""
        rs = [r.radius_from_froude_m for r in self.rows[1:]]
        return sum(rs) / len(rs), min(rs), max(rs)

    def to_dict(self) -> dict:
        mean, lo, hi = self.implied_radius()
        return {"pitch_radius_m": self.pitch_radius_m, "rT_over_ra": self.rT_over_ra, "g": self.g,
                "froude_mismatches": [r.series for r in self.froude_mismatches],
                "discharge_mismatches": [r.series for r in self.discharge_mismatches],
                "implied_radius_from_froude_m": {"mean": mean, "min": lo, "max": hi},
                "rows": [asdict(r) for r in self.rows]}

    def to_text(self) -> str:
        lines = [f"Table 5-1 check: Fr^2 = v^2/(g r_T) (Eq. 9) with r_T = {self.pitch_radius_m:g} m, "
                 f"g = {self.g:g} m/s^2; class by Table 2-2 with r_T/r_a = {self.rT_over_ra:.3f}", "",
                 f"{'series':<7}{'N':>5}{'v print':>9}{'v(N)':>8}{'Fr2 print':>11}{'Eq. 9':>8}{'':>3}"
                 f"{'r=v/w':>8}{'r=v2/gFr2':>11}{'Fr2(N,r_T)':>11}{'r=gFr2/w2':>11}  {'class print':<12}"
                 f"{'Eq. 9':<12}"]
        lines.append("-" * len(lines[-1]))
        for r in self.rows:
            lines.append(
                f"{r.series:<7}{r.drum_speed_rpm:>5.0f}{r.belt_speed_printed:>9.2f}{r.belt_speed_from_rpm:>8.3f}"
                f"{r.froude_squared_printed:>11}{r.froude_squared_eq9:>8.3f}{'' if r.froude_squared_ok else ' !!':>3}"
                f"{r.radius_from_rpm_m:>8.4f}{r.radius_from_froude_m:>11.4f}{r.froude_squared_from_rpm:>11.3f}"
                f"{r.radius_from_rpm_froude_m:>11.4f}  {r.discharge_printed:<12}"
                f"{r.discharge_eq9:<12}{'' if r.discharge_ok else '!!'}")
        mean, lo, hi = self.implied_radius()
        n = len(self.rows)
        lines += ["",
                  f"Discharge class: {n - len(self.discharge_mismatches)} of {n} rows as printed.",
                  f"Fr^2: {n - len(self.froude_mismatches)} of {n} rows within the rounding of the print; "
                  f"not matching: {', '.join(r.series for r in self.froude_mismatches) or 'none'}.",
                  f"The printed Fr^2 imply r = v^2/(g Fr^2) = {mean:.4f} m ({lo:.4f} ... {hi:.4f}, "
                  f"rows II-VIII), not r_T = {self.pitch_radius_m:g} m: Eq. 9 with r_T gives Fr^2 "
                  f"{(mean / self.pitch_radius_m - 1):+.1%} relative to the print.",
                  f"The printed N and v imply r = v/omega = "
                  f"{sum(r.radius_from_rpm_m for r in self.rows[1:]) / (n - 1):.4f} m (rows II-VIII).",
                  f"The printed N and Fr^2 imply r = g Fr^2/omega^2 = "
                  f"{sum(r.radius_from_rpm_froude_m for r in self.rows[1:]) / (n - 1):.4f} m "
                  f"({min(r.radius_from_rpm_froude_m for r in self.rows[1:]):.4f} ... "
                  f"{max(r.radius_from_rpm_froude_m for r in self.rows[1:]):.4f}, rows II-VIII); "
                  f"with r_T the rpm column gives Fr^2(N, r_T) = omega^2 r_T / g (column Fr2(N,r_T)).",
                  "No radius of the machine (drum 0.200 m, r_T 0.205 m, tip r_a 0.311 m) reproduces the "
                  "print; the model reports Eq. 9 with r_T."]
        return "\n".join(lines)


def check_speed_table(description: ElevatorDescription | None = None, g: float = 9.81) -> SpeedCheck:
    """Recompute Table 5-1 with Eq. 9 and Table 2-2 (default: the test elevator)."""
    d = description if description is not None else ElevatorDescription()
    r_T = d.head_pitch_radius_m
    ratio = tip_radius_ratio(r_T, d.bucket.projection_m)
    rows = []
    for series, n_s, v_s, fr_s, cls in printed_test_elevator_tables()["table_5_1"]["rows"]:
        n, v, fr_p = float(n_s), float(v_s), float(fr_s)
        omega = 2.0 * math.pi * n / 60.0
        fr = froude_squared(v, r_T, g)
        dv, dfr = _half_unit(v_s), _half_unit(fr_s)
        fr_lo, fr_hi = froude_squared(v - dv, r_T, g), froude_squared(v + dv, r_T, g)
        ok = fr_lo <= fr_p + dfr and fr_hi >= fr_p - dfr
        c = discharge_from_froude(fr, ratio)
        rows.append(SpeedRow(series=series, drum_speed_rpm=n, belt_speed_printed=v,
                             belt_speed_from_rpm=omega * r_T, froude_squared_printed=fr_s,
                             froude_squared_eq9=fr, froude_squared_ok=ok,
                             radius_from_rpm_m=v / omega, radius_from_froude_m=v * v / (g * fr_p),
                             froude_squared_from_rpm=omega * omega * r_T / g,
                             radius_from_rpm_froude_m=g * fr_p / (omega * omega),
                             discharge_printed=cls, discharge_eq9=c, discharge_ok=(c == cls)))
    return SpeedCheck(rows=tuple(rows), pitch_radius_m=r_T, rT_over_ra=ratio, g=g)
