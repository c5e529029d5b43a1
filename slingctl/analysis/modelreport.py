"""The field analysis in numbers and words: its JSON summary, its Markdown, and the generated
sections of the model page and the README (`docs_section`, `readme_paragraph`), which a test
compares with what the analysis computes.

Rewrite those sections from a run's ``models.json`` with
``python -m slingctl.analysis.modelreport results/models/models.json .`` (the second argument
is the checkout).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import SlingctlError
from ..fileio import write_text
from ..tables import markdown_table
from .crossvalidation import SPLITS
from .fitting import FIT_PARAMETERS

#: Markers around the generated text in docs/model.md and README.md.
DOCS_MARKERS = ("<!-- analysis models: begin -->", "<!-- analysis models: end -->")
README_MARKERS = ("<!-- analysis models readme: begin -->", "<!-- analysis models readme: end -->")
#: The selected model's control reading under the document's "control" (named apart from its
#: "selected", the selected candidate's key: a JSON key has one unit wherever it appears).
SELECTED_CONTROL = "selected model"
#: The control readings of the tables (keys of "control") and their column headers.
CONTROL_COLUMNS = ("field", "Simulation 2", SELECTED_CONTROL)
CONTROL_HEADERS = ("field", "Simulation 2", "selected")


def _best(entries, column: str) -> str:
    return min(entries, key=lambda e: e[column])["key"]


def _mean_scores(validation) -> dict:
    keys = dict.fromkeys(r["key"] for r in validation)
    return {k: float(np.mean([r["score"] for r in validation if r["key"] == k])) for k in keys}


def summary(*, folder: Path, quick: bool, field, noise: dict, baselines: dict, entries: list,
            selected: str, synthetic: list, validation: list, control: dict, field_reading: dict,
            y_rms_limit: float, criterion: str) -> dict:
    """The JSON document of the analysis (SI units throughout)."""
    chosen = next(e for e in entries if e["key"] == selected)
    runner = entries[1] if len(entries) > 1 else None
    scores = _mean_scores(validation)
    return {
        "folder": str(folder), "quick": quick, "field": str(field.source),
        "frames": int(field.t.size),
        "noise": {axis: estimate.to_dict() for axis, estimate in noise.items()},
        "baselines": baselines, "criterion": criterion, "selected": selected,
        "selected_label": chosen["label"],
        "runner_up": runner["key"] if runner else None,
        "margin": runner[criterion] - chosen[criterion] if runner else math.inf,
        "best_by": {"bic": _best(entries, "bic"), "aic": _best(entries, "aic"),
                    "bic_iid": _best(entries, "bic_iid"), "aic_iid": _best(entries, "aic_iid"),
                    "cross_validation": min(scores, key=scores.get)},
        "cross_validation_score": scores,
        "checks": {"x_rms_below_no_motion": chosen["x_rms"] < baselines["no_motion_x_rms"],
                   "x_rms_below_constant": chosen["x_rms"] < baselines["constant_x_rms"],
                   "y_rms_within_limit": chosen["y_rms"] <= y_rms_limit,
                   "y_rms_limit": y_rms_limit},
        "candidates": entries, "synthetic": synthetic,
        "synthetic_recovered": sum(s["recovered"] for s in synthetic),
        "cross_validation": validation,
        "control": {"field": field_reading, **control},
    }


def _mm(value: float, digits: int = 3) -> str:
    return f"{value * 1e3:.{digits}f}"


def _number(value: float, fmt: str = ".3g") -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{value:{fmt}}"


def candidate_table(document: dict) -> str:
    """Every candidate: fitted parameters, x and y RMS, the error model's scale and
    correlations, differences of the criteria from the best, cross-validation score."""
    scores = document["cross_validation_score"]
    header = ["candidate", "k", "x RMS (mm)", "y RMS (mm)", "s", "ρx", "ρy", "ΔBIC", "ΔAIC",
              "ΔBIC indep.", "CV score"]
    rows = [[e["key"], str(e["fitted_parameters"]), _mm(e["x_rms"]), _mm(e["y_rms"]),
             f"{e['scale']:.0f}", f"{e['rho_x']:.3f}", f"{e['rho_y']:.3f}",
             f"{e['delta_bic']:.1f}", f"{e['delta_aic']:.1f}", f"{e['delta_bic_iid']:.1f}",
             f"{scores[e['key']]:.0f}"] for e in document["candidates"]]
    return markdown_table(header, rows)


def parameter_table(entry: dict) -> str:
    """The fitted parameters of one candidate with their standard errors and profiles."""
    profiles = {p["name"]: p for p in entry["profiles"]}
    header = ["parameter", "value", "standard error", "unit", "profile"]
    rows = []
    for p in entry["parameters"]:
        prof = profiles.get(p["name"])
        reading = ("on the edge of its range" if p["at_bound"] else "")
        if prof:
            reading = "; ".join(x for x in (reading, "flat" if prof["flat"] else "",
                                            "Gaussian" if prof["gaussian"] else
                                            "not Gaussian") if x)
        rows.append([p["name"], f"{p['value']:.4g}", _number(p["sigma"], ".2g"), p["unit"],
                     reading])
    return markdown_table(header, rows)


def control_table(document: dict) -> str:
    """Step metrics, equivalent damping and frequency, release modes: field, Simulation 2,
    selected model."""
    c = document["control"]
    rows = []

    def metric(name, label, factor, fmt):
        rows.append([label] + [_number(c[k]["metrics"][name] * factor, fmt)
                               for k in CONTROL_COLUMNS])

    metric("rise_time", "rise time 10-90 % (ms)", 1e3, ".2f")
    metric("overshoot", "overshoot (%)", 100, ".1f")
    metric("settling_time_absolute", "settling ±1 BL (ms)", 1e3, ".1f")
    for method in ("overshoot", "least-squares"):
        rows.append([f"ζ ({method})"] + [_number(c[k]["equivalent"][method]["zeta"], ".3f")
                                         for k in CONTROL_COLUMNS])
        rows.append([f"ωn ({method}, rad/s)"] + [_number(c[k]["equivalent"][method]["wn"],
                                                         ".0f") for k in CONTROL_COLUMNS])
    for axis in ("y", "x"):
        rows.append([f"release {axis}-mode ζ"] + ["n/a"] + [
            _number(c[k]["release"][axis]["zeta"], ".3f") for k in CONTROL_COLUMNS[1:]])
    return markdown_table(["", *CONTROL_HEADERS], rows)


def _selection_sentences(document: dict) -> list[str]:
    candidates = document["candidates"]
    chosen = next(e for e in candidates if e["key"] == document["selected"])
    base = document["baselines"]
    gain = min(e["log_likelihood"] - e["log_likelihood_iid"] for e in candidates)
    scale = [e["scale"] for e in candidates]
    text = [f"Every candidate misses the recording by {min(scale):.0f} to {max(scale):.0f} "
            f"times its tracking noise (the scale s), and its residuals are smooth in time "
            f"(ρ, their lag-one correlation, at least "
            f"{min(min(e['rho_x'], e['rho_y']) for e in candidates):.2f}): they are model error, "
            f"not noise. The likelihood with autocorrelated errors is higher than the one with "
            f"independent errors by at least {gain:.0f} in log L for every candidate, so it is "
            f"the one that selects (ΔBIC, ΔAIC); the independent one (ΔBIC indep.) counts the "
            f"{2 * document['frames']} values as independent evidence and overstates it.",
            f"The smallest BIC selects **{chosen['key']}** ({chosen['label']}): x RMS "
            f"{_mm(chosen['x_rms'])} mm, y RMS {_mm(chosen['y_rms'])} mm, "
            f"{_lead(document, 'BIC units ')}. "
            f"A web that does not move sideways scores {_mm(base['no_motion_x_rms'])} mm in x, "
            f"one that jumps to a constant x {_mm(base['constant_x_rms'])} mm."]
    best_by = document["best_by"]
    agree = [name for name, key in best_by.items() if key == document["selected"]]
    disagree = {name: key for name, key in best_by.items() if key != document["selected"]}
    if disagree:
        text.append("Other readings differ: " + "; ".join(
            f"{_criterion_name(name)} prefers {key}" for name, key in disagree.items())
            + (f" (agreeing: {', '.join(_criterion_name(n) for n in agree)})." if agree
               else "."))
    return text


def _criterion_name(name: str) -> str:
    return {"aic": "AIC", "bic": "BIC", "aic_iid": "AIC with independent errors",
            "bic_iid": "BIC with independent errors",
            "cross_validation": "cross-validation"}[name]


def _identifiability_sentences(document: dict) -> list[str]:
    chosen = next(e for e in document["candidates"] if e["key"] == document["selected"])
    ident = chosen["identifiability"]
    profiles = {p["name"]: p for p in chosen["profiles"]}
    flat = [n for n, p in profiles.items() if p["flat"]]
    not_gaussian = [n for n, p in profiles.items() if not p["gaussian"]]
    text = []
    if ident["at_bound"]:
        text.append(f"On the edge of their ranges (not determined inside them): "
                    f"{', '.join(ident['at_bound'])}.")
    if ident["correlated"]:
        text.append("Correlated above 0.95: " + ", ".join(
            f"{c['pair'][0]}-{c['pair'][1]} ({c['correlation']:+.3f})"
            for c in ident["correlated"]) + ".")
    if flat:
        text.append(f"Flat profiles (the deviance stays below 1 over the scanned range): "
                    f"{', '.join(flat)}.")
    if not_gaussian:
        text.append(f"Profiles that the Gaussian approximation does not describe: "
                    f"{', '.join(not_gaussian)}; their standard errors are not confidence "
                    f"intervals.")
    others = sorted({n for e in document["candidates"] for n in
                     e["identifiability"]["at_bound"]})
    if others:
        text.append(f"Across all candidates, parameters that end on an edge of their range: "
                    f"{', '.join(others)}.")
    return text


def _check_sentences(document: dict) -> list[str]:
    synthetic = document["synthetic"]
    recovered = document["synthetic_recovered"]
    missed = [f"{s['truth']} (picked {s['selected']})" for s in synthetic if not s["recovered"]]
    errors = [abs(z) for s in synthetic for z in s["parameter_errors"].values()
              if math.isfinite(z)]
    text = [f"Synthetic check: of {len(synthetic)} recordings simulated from candidates with "
            f"noise as large and as smooth as their field residuals (the fitted s and ρ), the "
            f"BIC picked the true one {recovered} times"
            + (f"; it missed {', '.join(missed)}." if missed else ".")
            + (f" Refitted by their own candidate, the recovered values are up to "
               f"{max(errors):.1f} standard errors from the values they were simulated with"
               + (": with errors this smooth the standard errors understate the uncertainty."
                  if max(errors) > 3 else ".") if errors else "")]
    rows = [r for r in document["cross_validation"] if r["split"] == SPLITS[True][0]]
    best = min(rows, key=lambda r: r["score"])
    chosen = next(r for r in rows if r["key"] == document["selected"])
    text.append(f"Cross-validation (fit before {best['split'] * 1e3:.0f} ms, predict the rest): "
                f"the best prediction is {best['key']}'s (x {_mm(best['x_rms_test'])} mm, "
                f"y {_mm(best['y_rms_test'])} mm RMS after the split); the selected model "
                f"predicts x {_mm(chosen['x_rms_test'])} mm, y {_mm(chosen['y_rms_test'])} mm.")
    return text


def _control_sentences(document: dict) -> list[str]:
    c = document["control"]
    paper, chosen = c["Simulation 2"], c[SELECTED_CONTROL]
    text = [f"Simulation 2 reads as ζ = {paper['equivalent']['overshoot']['zeta']:.2f} from its "
            f"overshoot, the field as {c['field']['equivalent']['overshoot']['zeta']:.2f}, the "
            f"selected model as {chosen['equivalent']['overshoot']['zeta']:.2f}."]
    for name, reading in (("Simulation 2", paper), ("the selected model", chosen)):
        text.append(f"Design question for {name} (overshoot < 10 %, settling ±1 BL < 40 ms, "
                    f"rise < 10 ms): {reading['design']['sentence']}.")
    return text


#: What a candidate's extra free parameters mean, for the robust findings.
FEATURES = {"kx": "kx free", "a": "a stiffness asymmetry",
            "dL": "the radial rest lengths free (dL, or dL1 and dL2)"}


def _features(entry: dict) -> set:
    free = set(entry["free"])
    found = {name for name in ("kx", "a") if name in free}
    if free & {"dL", "dL1", "dL2"}:
        found.add("dL")
    return found


def _robust_sentences(document: dict) -> list[str]:
    by_key = {e["key"]: e for e in document["candidates"]}
    best = {by_key[k]["key"]: by_key[k] for k in document["best_by"].values()}
    shared = set.intersection(*(_features(e) for e in best.values()))
    formulations = {e["preset"] for e in best.values()}
    text = [f"Best candidates by the five readings (BIC, AIC, both with independent errors, "
            f"cross-validation): {', '.join(best)}."]
    if shared:
        text.append("Every one of them has " + " and ".join(FEATURES[f] for f in sorted(shared))
                    + ".")
    text.append("They agree on the formulation." if len(formulations) == 1 else
                "They do not agree on the formulation (reference and consistent both appear).")
    for feature, axis, words in (("dL", "y", "freeing the radial rest lengths"),
                                 ("kx", "x", "kx free")):
        with_it = [e for e in document["candidates"] if feature in _features(e)]
        without = [e for e in document["candidates"] if feature not in _features(e)]
        if with_it and without:
            a = min(without, key=lambda e: e[f"{axis}_rms"])
            b = min(with_it, key=lambda e: e[f"{axis}_rms"])
            text.append(f"Best {axis} RMS without {words}: {_mm(a[f'{axis}_rms'])} mm "
                        f"({a['key']}); with it: {_mm(b[f'{axis}_rms'])} mm ({b['key']}).")
    reference, chosen = by_key.get("reference"), by_key[document["selected"]]
    if reference:
        text.append(f"y RMS: {_mm(chosen['y_rms'])} mm for the selected model, "
                    f"{_mm(reference['y_rms'])} mm for the reference formulation fitted the "
                    f"same way; x RMS {_mm(chosen['x_rms'])} mm and {_mm(reference['x_rms'])} mm.")
    return text


def _range_sentence() -> str:
    parts = [f"{name} {p.lower:.3g} to {p.upper:.3g}" + ("" if p.unit == "1" else f" {p.unit}")
             for name, p in FIT_PARAMETERS.items()]
    return "Ranges of the fitted parameters: " + "; ".join(parts) + "."


def _bullets(sentences) -> list[str]:
    return [f"- {sentence}" for sentence in sentences]


def docs_section(document: dict) -> str:
    """The generated part of the model page (between `DOCS_MARKERS`)."""
    noise = document["noise"]
    chosen = next(e for e in document["candidates"] if e["key"] == document["selected"])
    parts = [
        DOCS_MARKERS[0],
        f"{len(document['candidates'])} candidates, {document['frames']} frames per axis. "
        f"Measurement noise ({noise['x']['method']}): x {noise['x']['sigma'] * 1e6:.2f} µm, "
        f"y {noise['y']['sigma'] * 1e6:.2f} µm. {_range_sentence()}",
        "",
        candidate_table(document), "",
        *_bullets(_selection_sentences(document)), "",
        "The selected model's parameters (profiles: deviance against the Gaussian "
        "approximation):", "", parameter_table(chosen), "",
        *_bullets(_identifiability_sentences(document)), "",
        *_bullets(_check_sentences(document)), "",
        *_bullets(_robust_sentences(document)), "",
        control_table(document), "",
        *_bullets(_control_sentences(document)),
        DOCS_MARKERS[1]]
    return "\n".join(parts) + "\n"


def _multiples(reading: dict) -> str:
    multiples = reading["design"]["multiples"]
    if multiples is None:
        return "no design in the ranges"
    names = {"radial.stiffnessScale": "radial", "tension.stiffnessScale": "tension",
             "web.dragScale": "drag"}
    return ", ".join(f"{names.get(k, k)} x {v:.3g}" for k, v in multiples.items())


def _design_words(control: dict) -> str:
    return (f"the design question of the design section below asks of it "
            f"{_multiples(control[SELECTED_CONTROL])} of its own values (of Simulation 2: "
            f"{_multiples(control['Simulation 2'])})")


def readme_paragraph(document: dict) -> str:
    """The generated README paragraph (between `README_MARKERS`)."""
    chosen = next(e for e in document["candidates"] if e["key"] == document["selected"])
    c = document["control"]
    others = sorted({k for k in document["best_by"].values() if k != document["selected"]})
    disagreement = (f" and other readings of the evidence prefer {', '.join(others)}"
                    if others else "")
    return "\n".join([
        README_MARKERS[0],
        f"`slingctl analysis models` fits {len(document['candidates'])} candidate models to both "
        f"axes of the field recording, weighted by its tracking noise (x "
        f"{document['noise']['x']['sigma'] * 1e6:.1f} µm, y "
        f"{document['noise']['y']['sigma'] * 1e6:.1f} µm). The BIC selects {chosen['key']} "
        f"({chosen['label']}: x RMS {_mm(chosen['x_rms'])} mm against "
        f"{_mm(document['baselines']['no_motion_x_rms'])} "
        f"mm for no sideways motion, y RMS {_mm(chosen['y_rms'])} mm), but every model misses "
        f"the recording by {min(e['scale'] for e in document['candidates']):.0f}+ times the "
        f"noise{disagreement}; it reads as ζ = "
        f"{c[SELECTED_CONTROL]['equivalent']['overshoot']['zeta']:.2f} (Simulation 2 "
        f"{c['Simulation 2']['equivalent']['overshoot']['zeta']:.2f}, the field "
        f"{c['field']['equivalent']['overshoot']['zeta']:.2f}), and {_design_words(c)}. What "
        f"this does and does not support: "
        f"[docs/model.md](docs/model.md#what-the-field-recording-says).",
        README_MARKERS[1]]) + "\n"


def replace_section(path: Path, markers, text: str) -> Path:
    """Replace the part of the file `path` between `markers` (both included) by `text`."""
    content = Path(path).read_text(encoding="utf-8")
    start, end = content.find(markers[0]), content.find(markers[1])
    if start < 0 or end < start:
        raise SlingctlError(f"{path} has no section marked {markers[0]} ... {markers[1]}")
    return write_text(path, content[:start] + text.rstrip("\n") +
                      content[end + len(markers[1]):])


def update_docs(document: dict, root: Path) -> list[Path]:
    """Write the generated sections into ``docs/model.md`` and ``README.md`` under `root`."""
    root = Path(root)
    return [replace_section(root / "docs" / "model.md", DOCS_MARKERS, docs_section(document)),
            replace_section(root / "README.md", README_MARKERS, readme_paragraph(document))]


def results_markdown(document: dict) -> str:
    """``models.md``: the generated model-page section with a title."""
    return "# Candidate models fitted to the field recording\n\n" + docs_section(document)


def _lead(document: dict, units: str = "") -> str:
    """How far the selected candidate is ahead of the runner-up, ``"12.3 ahead of reference"``
    (``"the only candidate fitted"`` without one: ``--candidates`` named one)."""
    if document["runner_up"] is None:
        return "the only candidate fitted"
    return f"{document['margin']:.1f} {units}ahead of {document['runner_up']}"


def headlines(document: dict) -> list[str]:
    """A few lines for the terminal."""
    chosen = next(e for e in document["candidates"] if e["key"] == document["selected"])
    return [f"selected {chosen['key']} by {document['criterion'].upper()} "
            f"({_lead(document)}): x RMS "
            f"{_mm(chosen['x_rms'])} mm, y RMS {_mm(chosen['y_rms'])} mm",
            "best by " + ", ".join(f"{_criterion_name(k)}: {v}"
                                   for k, v in document["best_by"].items()),
            f"synthetic check: {document['synthetic_recovered']} of "
            f"{len(document['synthetic'])} truths recovered"]


def main(argv=None) -> int:
    """``python -m slingctl.analysis.modelreport MODELS_JSON CHECKOUT``: `update_docs`."""
    import json
    import sys
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print("usage: python -m slingctl.analysis.modelreport MODELS_JSON CHECKOUT",
              file=sys.stderr)
        return 2
    document = json.loads(Path(args[0]).read_text(encoding="utf-8"))
    for path in update_docs(document, Path(args[1])):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
