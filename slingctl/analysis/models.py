"""What the field recording says about the physics: candidate models fitted to both axes, and
model selection with its checks.

Steps (each in its own module):

1. the measurement noise of x and y from the recording (`noise`);
2. every candidate (`candidates`) fitted to x and y together, weighted by that noise, from
   several starts (`jointfit`), with its log-likelihood, AIC and BIC (`likelihood`);
3. the ranking and the selected model, what each fit cannot identify (`selection`), and the
   profile likelihoods of the selected model's parameters (`profiles`; in a full run also of
   every other candidate's unidentified ones);
4. the synthetic check (`recovery`) and the cross-validation in time (`crossvalidation`);
5. the control reading of Simulation 2 and of the selected model (`consequences`).

Written: ``models.json`` (everything), ``models_candidates.csv``, ``models_parameters.csv``,
``models_curves.csv`` (the recording and every fit at its frames), ``models_crossvalidation.csv``,
``models_synthetic.csv``, ``models.md`` and the figures
``models_fits``, ``models_criteria``, ``models_profiles`` (PNG and SVG).  `--quick` profiles
with fewer points, checks the synthetic recovery of three truths (the selected model, the
reference and the consistent formulation) among five competitors instead of every candidate
against every other, and cross-validates at one split instead of three; the fits themselves
are the same.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..errors import SlingctlError
from ..fielddata import shared_recording_text
from ..locate import fmu_path
from ..parameters import resolve
from ..progress import SILENT, Progress, advance
from ..provenance import per_row
from ..seeds import seed_type
from . import modelfigures, modelreport
from .candidates import by_key, candidates as all_candidates
from .consequences import consequences, field_reading
from .crossvalidation import SPLITS, cross_validate
from .field import load_field
from .fitting import FIT_PARAMETERS
from .jointfit import AXES, FieldData, FieldFitter, rms
from .output import results_folder, save_figure, write_csv, write_markdown, write_summary
from .profiles import profile
from .recovery import recover
from .selection import CRITERION, identifiability, ranking


def _units() -> dict[str, str]:
    """The unit of every column and key the analysis writes (see
    `slingctl.provenance.unit_of`): SI units, "1" for counts, likelihoods, criteria and
    scores, "" for names and switches; a fitted parameter's numbers in the unit of its row."""
    names = dict.fromkeys(("key", "label", "preset", "candidate", "name", "fmu_parameter",
                           "unit", "truth", "selected", "recovered", "at_bound", "grid", "flat",
                           "gaussian", "runner_up", "selected_label", "criterion"), "")
    ones = dict.fromkeys(("fitted_parameters", "log_likelihood", "log_likelihood_iid", "scale",
                          "scale_iid", "rho_x", "rho_y", "chi2", "starts", "condition_number",
                          "train_frames", "test_frames", "score", "noise_scale", "noise_rho",
                          "criteria", "parameter_errors", "correlation", "deviance",
                          "gaussian_deviance", "dof", "window", "order", "frames", "margin",
                          "synthetic_recovered", "cross_validation_score", "zeta",
                          # the design answers of `consequences` (margins are fractions)
                          "distance", "margins", "worst_margin", "multipliers", "set", "sets",
                          "invalid", "samples", "tolerance", "seed", "evaluations",
                          "grid_designs", "grid_feasible", "answer_digits"), "1")
    for criterion in ("aic", "bic", "aic_iid", "bic_iid"):  # delta_* follow (unit_of)
        ones.update({criterion: "1", f"weight_{criterion}": "1"})
    metres = dict.fromkeys(("x_rms", "y_rms", "no_motion_x_rms", "constant_x_rms", "y_rms_limit",
                            *(f"{a}_rms_{part}" for a in AXES for part in ("train", "test")),
                            *(f"field_{a}" for a in AXES),
                            *(f"{c.key}_{a}" for c in all_candidates() for a in AXES)), "m")
    per_parameter = dict.fromkeys(("value", "sigma", "sigma_iid", "lower", "upper"),
                                  per_row("unit"))
    return {**names, **ones, **metres, **per_parameter, "release_time": "s", "split": "s",
            "wn": "1/s"}


#: Units of the tables' columns and the JSON's keys (module docstring).
UNITS = _units()

#: The issue's bounds on the selected model: x RMS below the no-motion baseline, y RMS at most.
Y_RMS_LIMIT = 0.65e-3
#: The truths of a quick synthetic check besides the selected model.
QUICK_TRUTHS = ("reference", "consistent")
#: Refits of the selected candidate from a better point its profiles found.
POLISH_ROUNDS = 2


def add_arguments(parser) -> None:
    """--field, --candidates, --seed."""
    parser.add_argument("--field", default=None, metavar="PATH",
                        help="field trajectory, .csv or .mat (default: "
                             f"{shared_recording_text()})")
    parser.add_argument("--candidates", default=None,
                        help="comma-separated candidate keys to fit (default: all, e.g. "
                             "reference,consistent+kx+dL); a candidate starts from the optima "
                             "of the fitted candidates nested in it, so fewer candidates "
                             "fit from fewer starts")
    parser.add_argument("--seed", type=seed_type, default=0,
                        help="seed of the synthetic noise (default 0)")


def chosen_candidates(keys: str | None) -> list:
    """The candidates of a ``--candidates`` list (all without one); SlingctlError for an
    unknown key."""
    known = {c.key: c for c in all_candidates()}
    if keys is None:
        return list(known.values())
    wanted = [k.strip() for k in keys.split(",") if k.strip()]
    unknown = [k for k in wanted if k not in known]
    if unknown or not wanted:
        raise SlingctlError(f"unknown candidate(s) {', '.join(unknown) or 'none given'}; "
                            f"choose from {', '.join(known)}")
    return by_key(wanted)


def baselines(trajectory) -> dict:
    """x RMS of the models that explain nothing: no motion at all (x stays at the first
    frame's) and the best constant (the spider jumps to one x and stays)."""
    return {"no_motion_x_rms": rms(trajectory.x),
            "constant_x_rms": float(np.std(trajectory.x))}


def parameter_rows(key: str, fitted) -> list[dict]:
    """One row per fitted parameter: value, standard errors (autocorrelated and independent
    errors), range, on an edge."""
    r = fitted.result
    return [{"candidate": key, "name": n, "fmu_parameter": FIT_PARAMETERS[n].parameter,
             "unit": FIT_PARAMETERS[n].unit, "value": float(v), "sigma": float(s),
             "sigma_iid": float(si), "lower": FIT_PARAMETERS[n].lower,
             "upper": FIT_PARAMETERS[n].upper, "at_bound": bool(b)}
            for n, v, s, si, b in zip(r.names, r.values, fitted.sigma, r.sigma, r.at_bound)]


def curves(trajectory, fits) -> pd.DataFrame:
    """The recording and every candidate's fitted displacement at its frames (m): columns
    ``time``, ``field_x``, ``field_y``, ``<candidate>_x``, ``<candidate>_y``."""
    columns = {"time": trajectory.t, **{f"field_{a}": getattr(trajectory, a) for a in AXES}}
    for key, fitted in fits.items():
        columns.update({f"{key}_{a}": fitted.displacements[a] for a in AXES})
    return pd.DataFrame(columns)


def candidate_entry(row: dict, fitted, profiles: list) -> dict:
    """A candidate's entry of the JSON: its ranking row, parameters, correlations, what it
    cannot identify, its profiles."""
    r = fitted.result
    return {**row, **fitted.candidate.to_dict(), "starts": fitted.starts,
            "release_time": fitted.shift, "parameters": parameter_rows(row["key"], fitted),
            "fmu_parameters": dict(fitted.parameters),
            "correlation": {"names": list(r.names), "matrix": fitted.correlation.tolist()},
            "condition_number": r.condition, "identifiability": identifiability(fitted),
            "profiles": profiles}


def select_and_profile(fitter: FieldFitter, fits: dict, quick: bool) -> tuple:
    """The ranking, the selected candidate and its profiles.  A profile that finds a better
    optimum than the fit's (`profiles.profile`'s ``better``) refits the candidate from there
    and ranks and profiles again (at most `POLISH_ROUNDS` times)."""
    for polish in range(POLISH_ROUNDS + 1):
        rows = ranking(fits)
        selected = rows[0]["key"]
        profiles = [profile(fitter, fits[selected], n, quick)
                    for n in fits[selected].result.names]
        better = [p["better"] for p in profiles if p["better"] is not None]
        if not better or polish == POLISH_ROUNDS:
            break
        refit = fitter.fit(fits[selected].candidate, extra_starts=better, search=False)
        if not refit.result.chi2 < fits[selected].result.chi2:
            break
        fits[selected] = refit
    return rows, selected, {selected: profiles}


def run(out=None, *, quick: bool = False, fmu=None, field=None, candidates: str | None = None,
        seed: int = 0, progress: Progress = SILENT) -> dict:
    """Fit, rank and check the candidates; see the module docstring."""
    chosen = chosen_candidates(candidates)
    measured = load_field(field)
    data = FieldData.of(measured)
    fmu = fmu_path() if fmu is None else fmu
    folder = results_folder("models", out)
    fits = {}
    with FieldFitter(data, fmu) as fitter:
        progress(f"fitting {len(chosen)} candidates to x and y")
        with progress.bar(len(chosen), "fits", unit="candidate") as bar:
            for candidate in chosen:
                fits[candidate.key] = fitter.fit(candidate, list(fits.values()))
                advance(bar)
        progress("profiling the selected candidate's parameters")
        rows, selected, profiles = select_and_profile(fitter, fits, quick)
        if not quick:
            progress("profiling what the other candidates cannot identify")
            for key, fitted in fits.items():
                if key != selected:
                    profiles[key] = [profile(fitter, fitted, n)
                                     for n in identifiability(fitted)["unidentified"]]
        truths = [selected] + [k for k in QUICK_TRUTHS if k in fits and k != selected]
        competitors = list(dict.fromkeys(truths + [r["key"] for r in rows[:3]]))
        progress("synthetic check: recordings simulated from the candidates, fitted again")
        synthetic = recover(fitter, fits, truths if quick else list(fits),
                            competitors if quick else list(fits), seed)
        progress("cross-validation: fitting the start of the launch, predicting the rest")
        validation = cross_validate(fitter, fits, SPLITS[quick])
    progress("control reading and design answer of Simulation 2 and the selected model")
    paper = resolve(fmu, "sim2")
    control = {"Simulation 2": consequences(paper, fmu),
               modelreport.SELECTED_CONTROL: consequences(fits[selected].parameters, fmu)}
    entries = [candidate_entry(row, fits[row["key"]], profiles.get(row["key"], []))
               for row in rows]
    summary = modelreport.summary(
        folder=folder, quick=quick, field=measured, noise=data.noise, baselines=baselines(measured),
        entries=entries, selected=selected, synthetic=synthetic, validation=validation,
        control=control, field_reading=field_reading(measured), y_rms_limit=Y_RMS_LIMIT,
        criterion=CRITERION)
    progress("writing the tables and figures")
    shown = dict.fromkeys([selected, *summary["best_by"].values(), "reference", "consistent"])
    figures = {"models_fits": modelfigures.fits_figure(measured, fits,
                                                       [k for k in shown if k in fits]),
               "models_criteria": modelfigures.criteria_figure(entries, summary["baselines"],
                                                               Y_RMS_LIMIT),
               "models_profiles": modelfigures.profiles_figure(selected, profiles[selected])}
    files = [write_csv(pd.DataFrame([{k: v for k, v in e.items() if not isinstance(
                 v, (list, dict))} for e in entries]), folder / "models_candidates.csv"),
             write_csv(pd.DataFrame([p for e in entries for p in e["parameters"]]),
                       folder / "models_parameters.csv"),
             write_csv(curves(measured, fits), folder / "models_curves.csv"),
             write_csv(pd.DataFrame(validation), folder / "models_crossvalidation.csv"),
             write_csv(pd.DataFrame([{k: v for k, v in s.items() if not isinstance(v, dict)}
                                     for s in synthetic]), folder / "models_synthetic.csv"),
             write_markdown(folder / "models.md", modelreport.results_markdown(summary))]
    for stem, figure in figures.items():
        files += save_figure(figure, folder, stem)
    files.append(write_summary(folder / "models.json", summary))
    return {**summary, "files": [str(f) for f in files],
            "headlines": modelreport.headlines(summary)}
