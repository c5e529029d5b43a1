"""Cross-validation in time: fit the start of the launch, predict the rest.

Each candidate is refitted to the frames before a split time (from its optimum on the whole
recording and from its preset) and then run over all frames; the prediction error is the RMS
of data minus model over the frames after the split, per axis, and as the mean squared residual
in units of the measurement noise (`score`, the two axes weighted as in the fit).
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from .jointfit import AXES, CandidateFit, FieldFitter, rms, start_from

#: Split times, s from the first frame: full and quick runs.
SPLITS = {False: (0.04, 0.05, 0.06), True: (0.05,)}


def cross_validate(fitter: FieldFitter, fits: Mapping[str, CandidateFit],
                   splits: Sequence[float]) -> list[dict]:
    """One row per candidate and split: training and prediction RMS per axis, and the score."""
    t = fitter.data.trajectory.t
    rows = []
    for split in splits:
        train = t < split
        for key, best in fits.items():
            launcher = fitter.launcher(best.candidate)
            start = start_from(best.candidate, best.parameters, best.shift, launcher)
            fitted = fitter.fit(best.candidate, mask=train, search=False,
                                extra_starts=[start, fitter.default_start(best.candidate)])
            model = fitter.model(best.candidate)
            predicted = model.displacements(fitted.result.values)
            row = {"split": split, "key": key, "train_frames": int(train.sum()),
                   "test_frames": int((~train).sum())}
            score = []
            for axis in AXES:
                residual = getattr(fitter.data.trajectory, axis) - predicted[axis]
                row[f"{axis}_rms_train"] = rms(residual[train])
                row[f"{axis}_rms_test"] = rms(residual[~train])
                score.append(residual[~train] / fitter.data.noise[axis].sigma)
            row["score"] = float(np.mean(np.square(np.concatenate(score))))
            rows.append(row)
    return rows

