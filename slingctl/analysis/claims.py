"""The paper's claims about its Fig. 6 and 7, each checked against a one-at-a-time sweep.

Every statement the paper makes about how Kr, Kt and Cw move the launch (section "Slingshot spider
dynamics as a function of web parameters" and the Fig. 6 and 7 captions) is one `Claim` with the
paper's words, where it says so, the numerical criterion used here and a check.  A check reads
the sweep of one formulation (the rows of `fig67.sweep` for it) and returns whether the claim
holds, with the numbers it looked at.

The criteria are stated once, in `CRITERIA`, and printed above the table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pandas as pd
from scipy.stats import spearmanr

from .output import markdown_table
from .runs import HORIZON

#: How the paper's words are read as numbers.
CRITERIA = (
    "a number the paper reads off its figures (~4 BL, 30 %, 24 ms) holds within 15 % relative;",
    "'monotonic' allows steps the wrong way of at most 0.1 percentage point, 0.01 ms or 0.01 BL "
    "(numerical noise, not a trend);",
    "'increases' / 'decreases' (a trend, not claimed monotonic) is a Spearman rank correlation "
    "with log(multiple) of at least 0.8 in size, with the right sign;",
    "a settling time that does not exist (the run does not settle within the 200 ms horizon) "
    "ranks as longer than any that does;",
    "'near the reference' is within a factor of 3 of multiple 1;",
    "an oscillation is a local extremum after the main peak farther than 0.1 BL from the rest "
    "point.",
)
APPROXIMATE = 0.15
TREND = 0.8
NEAR_FACTOR = 3.0
MONOTONE_SLACK = {"overshoot": 1e-3, "time": 1e-5, "bl": 1e-2}
#: "minimal or even non-existent" / "almost no" overshoot: below 2 %.
NO_OVERSHOOT = 0.02
#: "without any observable overshoot": below 1 % of the step.
UNOBSERVABLE = 0.01
#: "only affects the dynamics past the equilibrium": curves agree to 1 um before it.
SAME_CURVE = 1e-6
SETTLING = {"paper": ("settling_time_paper", "paper's rule"),
            "classical": ("settling_time_absolute", "classical ±1 BL")}


@dataclass(frozen=True)
class Finding:
    """The outcome of one check: whether the claim holds and what was measured."""

    holds: bool
    measured: str
    numbers: dict


@dataclass(frozen=True)
class Claim:
    """One statement of the paper with the criterion that tests it."""

    id: str
    source: str
    statement: str
    criterion: str
    check: Callable[["FormulationSweep"], Finding]


class FormulationSweep:
    """The sweep rows of one formulation, by parameter."""

    def __init__(self, frame: pd.DataFrame) -> None:
        self.frame = frame

    def family(self, symbol: str) -> pd.DataFrame:
        """Rows of one parameter with multiple > 0, by increasing multiple."""
        rows = self.frame[(self.frame.parameter == symbol) & (self.frame.multiple > 0)]
        return rows.sort_values("multiple").reset_index(drop=True)

    def at(self, symbol: str, multiple: float) -> pd.Series:
        """The row of one parameter at one multiple (0 only for Kt)."""
        rows = self.frame[(self.frame.parameter == symbol)
                          & np.isclose(self.frame.multiple, multiple, rtol=1e-9, atol=0)]
        if rows.empty:
            raise KeyError(f"the sweep has no {symbol} at {multiple:g} x")
        return rows.iloc[0]


# -- measuring helpers -------------------------------------------------------------------------

def _monotone(values, increasing: bool, slack: float) -> bool:
    steps = np.diff(np.asarray(values, dtype=float))
    return bool(np.all(steps >= -slack) if increasing else np.all(steps <= slack))


def _rank_correlation(multiples, values) -> float:
    values = _finite_or_inf(values)
    if np.all(values == values[0]):
        return 0.0
    return float(spearmanr(np.log(multiples), values).statistic)


def _near(value: float, target: float) -> bool:
    return math.isfinite(value) and abs(value - target) <= APPROXIMATE * abs(target)


def _ms(seconds: float, missing: str = "not settled") -> str:
    return missing if not math.isfinite(seconds) else f"{seconds * 1e3:.1f} ms"


def _pct(fraction: float) -> str:
    return f"{fraction * 100:.1f} %"


def _finite_or_inf(values) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    return np.where(np.isfinite(values), values, np.inf)


def _minimum(family: pd.DataFrame, column: str) -> tuple[float, float]:
    """(multiple, value) of the smallest value, undefined values ranked last."""
    values = _finite_or_inf(family[column])
    k = int(np.argmin(values))
    return float(family.multiple[k]), float(values[k])


def _sensitivity(sweep: FormulationSweep, symbol: str, column: str) -> float:
    """d column / d log10(multiple) between 0.5 x and 2 x."""
    low, high = sweep.at(symbol, 0.5)[column], sweep.at(symbol, 2.0)[column]
    return float((high - low) / math.log10(4.0))


# -- Kr ----------------------------------------------------------------------------------------

def _kr_faster_rise(s):
    f = s.family("Kr").dropna(subset=["rise_time"])
    ok = _monotone(f.rise_time, False, MONOTONE_SLACK["time"])
    return Finding(ok, f"rise time {_ms(f.rise_time.iloc[0])} at {f.multiple.iloc[0]:.3g} x → "
                   f"{_ms(f.rise_time.iloc[-1])} at 100 x; monotonic: {ok}",
                   {"multiples": f.multiple, "rise_time": f.rise_time})


def _kr_higher_overshoot(s):
    f = s.family("Kr")
    mono = _monotone(f.overshoot, True, MONOTONE_SLACK["overshoot"])
    above = float(s.at("Kr", 10.0).peak_above_bl)
    return Finding(mono and _near(above, 4.0),
                   f"overshoot monotonic: {mono}; peak {above:.2f} BL above the rest point at "
                   f"10 x ({float(s.at('Kr', 100.0).peak_above_bl):.2f} BL at 100 x)",
                   {"monotonic": mono, "peak_above_bl_10x": above})


def _kr_growing_vibrations(s):
    f = s.family("Kr")
    f = f[f.multiple >= 1.0]
    ok = _monotone(f.trough_below_bl, True, MONOTONE_SLACK["bl"])
    return Finding(ok, f"trough below the rest point after the peak: "
                   f"{f.trough_below_bl.iloc[0]:.2f} BL at 1 x → "
                   f"{f.trough_below_bl.iloc[-1]:.2f} BL at 100 x; monotonic: {ok}",
                   {"multiples": f.multiple, "trough_below_bl": f.trough_below_bl})


def _kr_tenth_no_overshoot(s):
    row = s.at("Kr", 0.1)
    ok = row.overshoot < UNOBSERVABLE and row.oscillations == 0
    return Finding(ok, f"at 0.1 x: overshoot {_pct(row.overshoot)}, "
                   f"{int(row.oscillations)} oscillations after the peak",
                   {"overshoot": row.overshoot, "oscillations": row.oscillations})


def _kr_farther_sooner(s):
    f = s.family("Kr")
    f = f[f.peak_above_bl > 0]
    peak_up = _monotone(f.peak, True, 0.0)
    time_down = _monotone(f.peak_time, False, MONOTONE_SLACK["time"])
    return Finding(peak_up and time_down,
                   f"over {f.multiple.iloc[0]:.3g}–100 x (runs that overshoot): peak "
                   f"{f.peak.iloc[0] * 1e3:.2f} → {f.peak.iloc[-1] * 1e3:.2f} mm "
                   f"(monotonic: {peak_up}), peak time {_ms(f.peak_time.iloc[0])} → "
                   f"{_ms(f.peak_time.iloc[-1])} (monotonic: {time_down})",
                   {"multiples": f.multiple, "peak": f.peak, "peak_time": f.peak_time})


def _kr_settles_sooner(rule):
    column, _ = SETTLING[rule]

    def check(s):
        f = s.family("Kr")
        rho = _rank_correlation(f.multiple, f[column])
        return Finding(rho <= -TREND, f"rank correlation {rho:+.2f}; {_ms(f[column].iloc[0])} at "
                       f"0.01 x, {_ms(s.at('Kr', 1.0)[column])} at 1 x, "
                       f"{_ms(f[column].iloc[-1])} at 100 x",
                       {"rank_correlation": rho, "multiples": f.multiple, column: f[column]})
    return check


def _kr_overshoot_0_to_80(s):
    f = s.family("Kr")
    mono = _monotone(f.overshoot, True, MONOTONE_SLACK["overshoot"])
    first, last = float(f.overshoot.iloc[0]), float(f.overshoot.iloc[-1])
    ok = mono and first < UNOBSERVABLE and _near(last, 0.80)
    return Finding(ok, f"{_pct(first)} at 0.01 x → {_pct(last)} at 100 x; monotonic: {mono}",
                   {"overshoot_low": first, "overshoot_high": last, "monotonic": mono})


def _kr_beyond_horizon(s):
    row = s.at("Kr", 0.01)
    f = s.family("Kr")
    at_end = f[f.peak_time >= HORIZON - 1e-9]
    largest = float(at_end.multiple.max()) if len(at_end) else math.nan
    ok = row.peak_time >= HORIZON - 1e-9 and not row.settled_paper
    return Finding(ok, f"at 0.01 x: maximum at {_ms(row.peak_time)} (end of record), paper's "
                   f"settling time {_ms(row.settling_time_paper)}; the maximum is at the end of "
                   f"the record up to {largest:.3g} x",
                   {"peak_time": row.peak_time, "settling_time_paper": row.settling_time_paper,
                    "largest_multiple_peak_at_horizon": largest})


# -- Kt ----------------------------------------------------------------------------------------

def _kt_rise_unaffected(s):
    f = s.frame[s.frame.parameter == "Kt"]
    spread_rise = float(f.rise_time.max() - f.rise_time.min())
    spread_cross = float(f.first_crossing_time.max() - f.first_crossing_time.min())
    mean = float(f.rise_time.mean())
    ok = spread_rise < 1e-5 and spread_cross < 1e-5 and _near(mean, 0.010)
    return Finding(ok, f"10–90 % rise time {mean * 1e3:.2f} ms, spread {spread_rise * 1e3:.4f} ms"
                   f"; first reaching the rest point {f.first_crossing_time.mean() * 1e3:.2f} ms, "
                   f"spread {spread_cross * 1e3:.4f} ms (Kt = 0 to 100 x)",
                   {"rise_time": mean, "rise_spread": spread_rise,
                    "first_crossing_spread": spread_cross})


def _kt_only_past_equilibrium(s):
    f = s.frame[s.frame.parameter == "Kt"]
    worst = float(f.deviation_before_crossing.max())
    return Finding(worst < SAME_CURVE, f"largest difference from the 1 x curve before it reaches "
                   f"the rest point: {worst:.2g} m", {"deviation": worst})


def _kt_zero_two_bl(s):
    above = float(s.at("Kt", 0.0).peak_above_bl)
    return Finding(_near(above, 2.0), f"Kt = 0: peak {above:.2f} BL above the rest point",
                   {"peak_above_bl": above})


def _kt_zero_more_vibration(s):
    zero, ref = s.at("Kt", 0.0), s.at("Kt", 1.0)
    higher = zero.overshoot > ref.overshoot
    more = zero.oscillations > ref.oscillations
    return Finding(bool(higher and more),
                   f"overshoot {_pct(zero.overshoot)} (Kt = 0) vs {_pct(ref.overshoot)} (1 x); "
                   f"oscillations after the peak {int(zero.oscillations)} vs "
                   f"{int(ref.oscillations)}",
                   {"overshoot": [zero.overshoot, ref.overshoot],
                    "oscillations": [zero.oscillations, ref.oscillations]})


def _kt_overshoot_down_undershoot_up(s):
    f = s.family("Kt")
    mono = _monotone(f.overshoot, False, MONOTONE_SLACK["overshoot"])
    rho = _rank_correlation(f.multiple, f.trough_below_bl)
    return Finding(mono and rho >= TREND,
                   f"overshoot monotonic decrease: {mono}; trough below the rest point "
                   f"{f.trough_below_bl.iloc[0]:.2f} → {f.trough_below_bl.iloc[-1]:.2f} BL, rank "
                   f"correlation {rho:+.2f}", {"monotonic": mono, "trough_rank": rho})


def _kt_ten_times(s):
    row = s.at("Kt", 10.0)
    ok = row.peak_above_bl < 1.0 and _near(row.trough_below_bl, 2.0)
    return Finding(bool(ok), f"at 10 x: peak {row.peak_above_bl:.2f} BL above, trough "
                   f"{row.trough_below_bl:.2f} BL below the rest point",
                   {"peak_above_bl": row.peak_above_bl, "trough_below_bl": row.trough_below_bl})


def _kt_sharper_peaks(s):
    f = s.family("Kt")
    ok = _monotone(f.time_above, False, MONOTONE_SLACK["time"])
    return Finding(ok, f"time above the rest point {_ms(f.time_above.iloc[0])} at 0.01 x → "
                   f"{_ms(f.time_above.iloc[-1])} at 100 x; monotonic: {ok}",
                   {"time_above": f.time_above})


def _kt_slower_undershoot(s):
    f = s.family("Kt")
    rho = _rank_correlation(f.multiple, f.time_below)
    def span(value):
        return _ms(value, "not back above within 200 ms")
    return Finding(rho >= TREND, f"duration of the excursion below the rest point after the peak: "
                   f"{span(f.time_below.iloc[0])} at 0.01 x, {span(s.at('Kt', 1.0).time_below)} "
                   f"at 1 x, {span(f.time_below.iloc[-1])} at 100 x (unfinished ranks longest); "
                   f"rank correlation {rho:+.2f}", {"time_below": f.time_below, "rank": rho})


def _kt_time_scale(s):
    high, top = s.at("Kt", 10.0), s.at("Kt", 100.0)
    slope = math.log(top.time_above / high.time_above) / math.log(10.0)
    return Finding(abs(slope + 0.5) <= 0.1, f"log-log slope of the time above the rest point "
                   f"against Kt over 10–100 x: {slope:+.3f} (sqrt(m/Kt) gives -0.5)",
                   {"slope": slope})


def _kt_overshoot_30_to_8(s):
    f = s.family("Kt")
    mono = _monotone(f.overshoot, False, MONOTONE_SLACK["overshoot"])
    first, last = float(f.overshoot.iloc[0]), float(f.overshoot.iloc[-1])
    ok = mono and _near(first, 0.30) and _near(last, 0.08)
    return Finding(ok, f"{_pct(first)} at 0.01 x → {_pct(last)} at 100 x; monotonic: {mono}",
                   {"overshoot_low": first, "overshoot_high": last, "monotonic": mono})


def _kt_overshoot_drop_35(s):
    f = s.family("Kt")
    drop = float(f.overshoot.iloc[0] - f.overshoot.iloc[-1])
    return Finding(_near(drop, 0.35), f"drop {drop * 100:.1f} percentage points "
                   f"({drop / f.overshoot.iloc[0]:.0%} of the 0.01 x value)", {"drop": drop})


def _kt_peak_time_10ms(s):
    f = s.family("Kt")
    drop = float(f.peak_time.iloc[0] - f.peak_time.iloc[-1])
    return Finding(_near(drop, 0.010), f"peak time drops by {drop * 1e3:.1f} ms", {"drop": drop})


def _kt_peak_time_24_15(s):
    f = s.family("Kt")
    first, last = float(f.peak_time.iloc[0]), float(f.peak_time.iloc[-1])
    mono = _monotone(f.peak_time, False, MONOTONE_SLACK["time"])
    ok = mono and _near(first, 0.024) and _near(last, 0.015)
    return Finding(ok, f"{_ms(first)} at 0.01 x → {_ms(last)} at 100 x; monotonic: {mono}",
                   {"peak_time_low": first, "peak_time_high": last})


def _kt_settling_minimum(rule):
    column, _ = SETTLING[rule]

    def check(s):
        where, value = _minimum(s.family("Kt"), column)
        ok = 1 / NEAR_FACTOR <= where <= NEAR_FACTOR and _near(value, 0.040)
        return Finding(ok, f"minimum {_ms(value)} at {where:.3g} x",
                       {"argmin": where, "minimum": value})
    return check


def _kt_settling_sharp_rise(rule):
    column, _ = SETTLING[rule]

    def check(s):
        f = s.family("Kt")
        where, value = _minimum(f, column)
        above = _finite_or_inf(f[f.multiple > where][column])
        worst = float(above.max()) if above.size else math.nan
        ok = math.isfinite(value) and above.size > 0 and worst >= 1.5 * value
        return Finding(bool(ok), f"minimum {_ms(value)} at {where:.3g} x; largest above it "
                       + (f"{_ms(worst)} ({worst / value:.2f} × the minimum)"
                          if math.isfinite(worst) else "not settled"),
                       {"minimum": value, "largest_above": worst})
    return check


def _kt_line_helps(rule):
    column, _ = SETTLING[rule]

    def check(s):
        zero, ref = s.at("Kt", 0.0), s.at("Kt", 1.0)
        faster = _finite_or_inf(ref[column]) < _finite_or_inf(zero[column])
        ok = ref.overshoot < zero.overshoot and faster
        return Finding(bool(ok), f"overshoot {_pct(zero.overshoot)} → {_pct(ref.overshoot)}, "
                       f"settling {_ms(zero[column])} → {_ms(ref[column])} (Kt = 0 → 1 x)",
                       {"overshoot": [zero.overshoot, ref.overshoot],
                        "settling": [zero[column], ref[column]]})
    return check


# -- Cw ----------------------------------------------------------------------------------------

def _cw_most_sensitive(s):
    slopes = {symbol: _sensitivity(s, symbol, "overshoot") for symbol in ("Kr", "Kt", "Cw")}
    ok = abs(slopes["Cw"]) == max(abs(v) for v in slopes.values())
    return Finding(ok, "d overshoot / d log10(multiple) between 0.5 x and 2 x: " + ", ".join(
        f"{k} {v * 100:+.1f} pp/decade" for k, v in slopes.items()), {"slopes": slopes})


def _cw_half(s):
    row = s.at("Cw", 0.5)
    ok = row.max_deviation_after_crossing_bl > 2.0
    return Finding(bool(ok), f"at 0.5 x: up to {row.max_deviation_after_crossing_bl:.2f} BL from "
                   f"the rest point after first reaching it, {int(row.oscillations)} oscillations",
                   {"max_deviation_bl": row.max_deviation_after_crossing_bl})


def _cw_double(s):
    row = s.at("Cw", 2.0)
    ok = 0 < row.overshoot < 0.10 and row.oscillations == 0
    return Finding(bool(ok), f"at 2 x: overshoot {_pct(row.overshoot)}, {int(row.oscillations)} "
                   f"oscillations after the peak (trough {row.trough_below_bl:.2f} BL below)",
                   {"overshoot": row.overshoot, "oscillations": row.oscillations})


def _passed_anchor(f: pd.DataFrame) -> str:
    off = f[f.left_web]
    return (f"; the spider passes a radial anchor (|x| up to {off.x_max.max():.3g} m) at "
            f"{', '.join(f'{m:.3g}' for m in off.multiple)} x") if len(off) else ""


def _cw_overdamped_high(s):
    f = s.family("Cw")
    f = f[(f.multiple >= 2.0) & (f.multiple <= 10.0)]
    ok = bool((f.oscillations == 0).all())
    return Finding(ok, "oscillations after the peak at " + ", ".join(
        f"{m:.3g} x: {int(n)}" for m, n in zip(f.multiple, f.oscillations)) + _passed_anchor(f),
        {"oscillations": f.oscillations})


def _cw_underdamped_low(s):
    f = s.family("Cw")
    f = f[(f.multiple >= 0.1) & (f.multiple <= 0.5)]
    ok = bool(((f.max_deviation_after_crossing_bl >= 2.0) & (f.oscillations >= 3)).all())
    return Finding(ok, f"over 0.1–0.5 x: at least {f.max_deviation_after_crossing_bl.min():.2f} BL "
                   f"from the rest point after reaching it, at least {int(f.oscillations.min())} "
                   f"oscillations", {"max_deviation_bl": f.max_deviation_after_crossing_bl})


def _cw_sixty(s):
    f = s.family("Cw")
    first = float(f.overshoot.iloc[0])
    ok = _near(first, 0.60) and first >= f.overshoot.max() - MONOTONE_SLACK["overshoot"]
    return Finding(ok, f"{_pct(first)} at 0.01 x (largest in the sweep {_pct(f.overshoot.max())})",
                   {"overshoot": first})


def _cw_none_above_ten(s):
    f = s.family("Cw")
    f = f[f.multiple > 10.0]
    worst = float(f.overshoot.max())
    return Finding(worst < NO_OVERSHOOT, f"largest overshoot above 10 x: {_pct(worst)}"
                   + _passed_anchor(f), {"largest": worst})


def _cw_overshoot_falls(s):
    f = s.family("Cw")
    mono = _monotone(f.overshoot, False, MONOTONE_SLACK["overshoot"])
    ok = mono and f.overshoot.min() < NO_OVERSHOOT
    return Finding(bool(ok), f"{_pct(f.overshoot.iloc[0])} at 0.01 x → "
                   f"{_pct(f.overshoot.iloc[-1])} at 100 x; monotonic: {mono}"
                   + _passed_anchor(f), {"monotonic": mono})


def _cw_settling_minimum(rule):
    column, _ = SETTLING[rule]

    def check(s):
        where, value = _minimum(s.family("Cw"), column)
        ok = 1 / NEAR_FACTOR <= where <= NEAR_FACTOR
        return Finding(ok, f"minimum {_ms(value)} at {where:.3g} x",
                       {"argmin": where, "minimum": value})
    return check


def _cw_settling_both_sides(s):
    f = s.family("Cw")
    where, _ = _minimum(f, "settling_time_absolute")
    below, above = f[f.multiple <= where], f[f.multiple >= where]
    rho_below = _rank_correlation(below.multiple, below.settling_time_absolute)
    rho_above = _rank_correlation(above.multiple, above.settling_time_absolute)
    ok = rho_below <= -TREND and rho_above >= TREND
    return Finding(ok, f"minimum at {where:.3g} x; rank correlation below it {rho_below:+.2f}, "
                   f"above it {rho_above:+.2f}; {_ms(f.settling_time_absolute.iloc[0])} at 0.01 x, "
                   f"{_ms(f.settling_time_absolute.iloc[-1])} at 100 x",
                   {"argmin": where, "rank_below": rho_below, "rank_above": rho_above})


def _settling_claims(make, id_, source, statement, criterion):
    return tuple(Claim(f"{id_}-{rule}", source, statement, f"{criterion} ({label} settling time)",
                       make(rule)) for rule, (_, label) in SETTLING.items())


TEXT = "text"
FIG6 = "Fig. 6 caption"
FIG7 = "Fig. 7 caption"

CLAIMS: tuple[Claim, ...] = (
    Claim("Kr-1", f"{FIG6} a; {TEXT}", "Increasing Kr leads to a faster increase in the initial "
          "displacement", "10–90 % rise time decreases monotonically with Kr", _kr_faster_rise),
    Claim("Kr-2", f"{FIG6} a", "Increasing Kr leads to higher overshoots (~4 BL above "
          "equilibrium)", "overshoot non-decreasing in Kr; peak at 10 x is 4 BL ± 15 % above the "
          "rest point", _kr_higher_overshoot),
    Claim("Kr-3", f"{FIG6} a", "...with subsequent increasingly large amplitude vibrations around "
          "the equilibrium point", "the trough below the rest point after the peak grows "
          "monotonically with Kr from 1 x to 100 x", _kr_growing_vibrations),
    Claim("Kr-4", f"{FIG6} a; {TEXT}", "An order of magnitude decrease in Kr: the system slowly "
          "approaches equilibrium without any observable overshoot (loses its ability to "
          "oscillate)", "at 0.1 x: overshoot < 1 % and no extremum after the peak farther than "
          "0.1 BL from the rest point", _kr_tenth_no_overshoot),
    Claim("Kr-5", TEXT, "As the radial stiffness increases, the spider travels a longer distance "
          "in a shorter time", "over the runs that overshoot, the peak rises and the peak time "
          "falls monotonically with Kr", _kr_farther_sooner),
    *_settling_claims(_kr_settles_sooner, "Kr-6", TEXT, "...and takes a shorter time to settle",
                      "settling time decreases with Kr: rank correlation <= -0.8"),
    Claim("Kr-7", f"{FIG7} a", "The overshoot increases monotonically from 0 (no peak) to 80 % "
          "with the increase in Kr", "monotonic; < 1 % at 0.01 x; 80 % ± 15 % at 100 x",
          _kr_overshoot_0_to_80),
    Claim("Kr-8", f"{FIG7} a", "At low Kr the system does not vibrate around the equilibrium, "
          "causing tp and ts to go beyond the max simulation time of 200 ms", "at 0.01 x the "
          "maximum is the last sample (200 ms) and the paper's settling time does not exist",
          _kr_beyond_horizon),
    Claim("Kt-1", TEXT, "Varying the tension line stiffness does not affect the rise time "
          "ts ≈ 10 ms", "over Kt = 0 and 0.01–100 x the 10–90 % rise time and the first time at "
          "the rest point vary by < 0.01 ms; rise time 10 ms ± 15 %", _kt_rise_unaffected),
    Claim("Kt-2", f"{FIG6} b", "Changing Kt only affects the dynamics past the equilibrium line",
          "before the 1 x run first reaches the rest point, every Kt run's y(t) is within 1 µm "
          "of it", _kt_only_past_equilibrium),
    Claim("Kt-3", TEXT, "In the limit of no tension line (Kt = 0) the system overshoots to almost "
          "two BL above the equilibrium point", "Kt = 0: peak 2 BL ± 15 % above the rest point",
          _kt_zero_two_bl),
    Claim("Kt-4", f"{FIG6} b", "Without any tension force the system achieves a higher overshoot "
          "and more subsequent vibrations", "Kt = 0 vs 1 x: larger overshoot and more extrema "
          "after the peak (> 0.1 BL from the rest point)", _kt_zero_more_vibration),
    Claim("Kt-5", TEXT, "As the stiffness of tension increases, the overshoot decreases while the "
          "undershoot increases", "overshoot non-increasing in Kt; the trough after the peak "
          "grows (rank correlation >= 0.8)", _kt_overshoot_down_undershoot_up),
    Claim("Kt-6", TEXT, "At 10 Kt the maximum displacement decreases to less than one body length "
          "above the equilibrium before bouncing into almost two body lengths below", "at 10 x: "
          "peak < 1 BL above; trough 2 BL ± 15 % below the rest point", _kt_ten_times),
    Claim("Kt-7", f"{FIG6} b", "As Kt increases, the vibration peaks become sharper above the "
          "equilibrium", "the time spent above the rest point in the first excursion falls "
          "monotonically with Kt", _kt_sharper_peaks),
    Claim("Kt-8", f"{FIG6} b", "...with larger and slower undershoot", "the following excursion "
          "below the rest point lasts longer with Kt (rank correlation >= 0.8)",
          _kt_slower_undershoot),
    Claim("Kt-9", TEXT, "Slightly above equilibrium the time scale is set by the tension line, "
          "t ~ sqrt(m_s/Kt)", "log-log slope of the time above the rest point against Kt over "
          "10–100 x is -0.5 ± 0.1", _kt_time_scale),
    Claim("Kt-10", TEXT, "Fig. 7b: a monotonic decrease (of the overshoot) from 30 % to almost 8 % "
          "across four orders of magnitude in Kt", "monotonic; 30 % ± 15 % at 0.01 x and "
          "8 % ± 15 % at 100 x", _kt_overshoot_30_to_8),
    Claim("Kt-11", f"{FIG7} b", "The overshoot decreases by almost 35 % as Kt increases from 0.01 "
          "to 100 x", "drop of 35 ± 15 % percentage points (the text's 30 → 8 % is a 22-point "
          "drop: the paper disagrees with itself)", _kt_overshoot_drop_35),
    Claim("Kt-12", TEXT, "The peak time is not as strongly influenced, decreasing by only ~10 ms "
          "over four orders in Kt", "tp(0.01 x) - tp(100 x) = 10 ms ± 15 %", _kt_peak_time_10ms),
    Claim("Kt-13", f"{FIG7} b", "The peak time slightly decreases from 24 ms to 15 ms as Kt "
          "increases", "monotonic; 24 ms and 15 ms ± 15 % at the ends", _kt_peak_time_24_15),
    *_settling_claims(_kt_settling_minimum, "Kt-14", f"{TEXT}; {FIG7} b", "The settling time has "
                      "a minimum of around 40 ms near the reference value of Kt", "the minimum "
                      "lies within 3 x of 1 x and is 40 ms ± 15 %"),
    *_settling_claims(_kt_settling_sharp_rise, "Kt-15", f"{FIG7} b", "...before sharply "
                      "increasing (larger undershoot at higher Kt)", "above the minimum the "
                      "settling time reaches at least 1.5 x the minimum"),
    *_settling_claims(_kt_line_helps, "Kt-16", TEXT, "The tension line stiffness assists in "
                      "preventing too much overshoot while decreasing the settling time",
                      "1 x vs Kt = 0: smaller overshoot and shorter settling"),
    Claim("Cw-1", f"{FIG6} c; {TEXT}", "The model is highly sensitive to web drag, compared to the "
          "other two parameters", "|d overshoot / d log10 multiple| between 0.5 x and 2 x is "
          "largest for Cw", _cw_most_sensitive),
    Claim("Cw-2", f"{FIG6} c", "Halving the damping coefficient causes the system to "
          "significantly vibrate over two body lengths around the equilibrium line", "at 0.5 x: "
          "more than 2 BL from the rest point after first reaching it", _cw_half),
    Claim("Cw-3", f"{FIG6} c", "Doubling the damping coefficient leads to a small overshoot as the "
          "system quickly approaches equilibrium without any noticeable oscillations", "at 2 x: "
          "0 < overshoot < 10 % and no extremum after the peak farther than 0.1 BL from the rest "
          "point", _cw_double),
    Claim("Cw-4", TEXT, "At a high damping coefficient (2 to 10 x Cw) the system gradually "
          "approaches equilibrium without any oscillations", "for 2–10 x: no extremum after the "
          "peak farther than 0.1 BL from the rest point", _cw_overdamped_high),
    Claim("Cw-5", TEXT, "At lower damping (0.1 to 0.5 x Cw) the system becomes highly underdamped "
          "and vibrates with several body lengths around the equilibrium point", "for 0.1–0.5 x: "
          "at least 2 BL from the rest point after reaching it and at least 3 oscillations",
          _cw_underdamped_low),
    Claim("Cw-6", f"{TEXT}; {FIG7} c", "The overshoot may reach up to 60 % at 0.01 Cw", "60 % ± "
          "15 % at 0.01 x and the largest of the sweep", _cw_sixty),
    Claim("Cw-7", TEXT, "At values larger than 10 Cw the overshoot is minimal or even non "
          "existent", "overshoot < 2 % for every multiple above 10 x", _cw_none_above_ten),
    Claim("Cw-8", f"{FIG7} c", "The overshoot decreases from around 60 % to almost no overshoot "
          "as damping increases", "monotonic decrease reaching < 2 %", _cw_overshoot_falls),
    *_settling_claims(_cw_settling_minimum, "Cw-9", f"{TEXT}; {FIG7} c", "The settling time shows "
                      "a minimum near the reference value Cw", "the minimum lies within 3 x of "
                      "1 x"),
    Claim("Cw-10", f"{TEXT}; {FIG7} c", "Above the minimum the system is overdamped and takes a "
          "long time to reach the ±1 BL envelope; below it, it fluctuates with high amplitudes: "
          "both increase the settling time", "classical ±1 BL settling time: rank correlation "
          "<= -0.8 below the minimum and >= 0.8 above it", _cw_settling_both_sides),
)


def evaluate(frame: pd.DataFrame) -> list[dict]:
    """Check every claim against the sweep of each formulation.

    Parameters
    ----------
    frame : DataFrame
        The rows of `fig67.sweep`.

    Returns
    -------
    list of dict
        Per claim: ``id``, ``source``, ``statement``, ``criterion`` and, per formulation,
        ``{"holds": bool, "measured": str, "numbers": dict}``.
    """
    sweeps = {name: FormulationSweep(rows) for name, rows in frame.groupby("formulation", sort=False)}
    results = []
    for claim in CLAIMS:
        entry = {"id": claim.id, "source": claim.source, "statement": claim.statement,
                 "criterion": claim.criterion}
        for name, sweep in sweeps.items():
            finding = claim.check(sweep)
            entry[name] = {"holds": bool(finding.holds), "measured": finding.measured,
                           "numbers": finding.numbers}
        results.append(entry)
    return results


def formulations(results: list[dict]) -> list[str]:
    """The formulation names present in checked claims, in order."""
    fixed = {"id", "source", "statement", "criterion"}
    return [k for k in results[0] if k not in fixed] if results else []


def tally(results: list[dict]) -> dict:
    """How many claims hold and fail, per formulation."""
    return {name: {"holds": sum(r[name]["holds"] for r in results),
                   "fails": sum(not r[name]["holds"] for r in results)}
            for name in formulations(results)}


def markdown(results: list[dict]) -> str:
    """The claims table as Markdown, with the criteria stated first."""
    names = formulations(results)
    header = ["id", "source", "the paper says", "criterion"] + [
        f"{name}" for name in names]
    rows = [[r["id"], r["source"], r["statement"], r["criterion"]]
            + [("**holds**" if r[n]["holds"] else "**does not hold**") + ": " + r[n]["measured"]
               for n in names] for r in results]
    counts = tally(results)
    lines = ["# The paper's claims about Fig. 6 and 7, checked against the sweep", "",
             "Base: Simulation 2 (x0 = -1.8 mm); final value = the rest point (y_eq = -y0). "
             "Criteria:", "", *(f"- {c}" for c in CRITERIA), "",
             "Tally: " + "; ".join(f"{n}: {c['holds']} hold, {c['fails']} do not"
                                   for n, c in counts.items()), ""]
    return "\n".join(lines) + "\n" + markdown_table(header, rows)
