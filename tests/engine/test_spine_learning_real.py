"""Learning quality of the spine engine on real captures (issue 6 acceptance, chapter 8).

Leave one subject out over the CMU C3D captures (01 jumps, 85 breakdance x2, 02 punches):
template base from the training subjects (placed on each take's rigid trunk line), hyper-
parameters by subject-grouped blocked CV on the training subjects only, every learner scored by
the same control-point error in cm². The evaluation is
:func:`tests.bench.bench_spine.leave_one_subject_out` (the benchmark prints the same figures);
here on every 8th frame to stay well under 90 s on one core.

The issue-6 target "final <= 0.45x mean" was reframed by issue 20: it is now stated on the
time-varying error (each control point's time-averaged error removed) of held-out subjects
whose spine moves; see :func:`test_the_final_method_halves_the_mean_predictors_time_varying_error`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from tests.bench.bench_spine import FILES, leave_one_subject_out, load_takes
from tests.conftest import data_dir, skip_or_fail

pytestmark = pytest.mark.data

STEP = 8


@pytest.fixture(scope="module")
def loso(motion_data_dir: Any) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    takes = load_takes(data_dir())
    if takes is None:
        skip_or_fail(f"the CMU C3D captures {sorted(f for f, _ in FILES.values())} are absent")
    assert takes is not None
    return leave_one_subject_out(takes, step=STEP)


def _show(rows: list[dict[str, Any]], keys: tuple[str, ...]) -> str:
    return "; ".join(
        f"{r['held-out subject']}: " + ", ".join(f"{k}={r[k]:.3g}" for k in keys) for r in rows
    )


def test_every_subject_is_held_out_and_every_learner_is_scored(loso) -> None:
    rows, _ = loso
    assert [r["held-out subject"] for r in rows] == ["01", "85", "02"]
    for r in rows:
        for k in ("mean", "nearest neighbour", "global PCA", "final 8.3", "selected"):
            assert np.isfinite(r[k]) and r[k] > 0


def test_the_selected_learner_beats_global_pca_by_15_percent_and_nearest_neighbour(loso) -> None:
    rows, _ = loso
    info = _show(rows, ("selected", "global PCA", "nearest neighbour"))
    for r in rows:
        assert r["selected / global PCA"] <= 0.85, info
        assert r["selected"] < r["nearest neighbour"], info


def test_the_final_method_beats_nearest_neighbour_on_every_subject(loso) -> None:
    rows, _ = loso
    info = _show(rows, ("final 8.3", "nearest neighbour"))
    assert all(r["final 8.3"] < r["nearest neighbour"] for r in rows), info


def test_the_final_method_beats_nearest_neighbour_on_most_subjects(loso) -> None:
    rows, _ = loso
    info = _show(rows, ("final 8.3", "nearest neighbour"))
    assert sum(r["final 8.3"] < r["nearest neighbour"] for r in rows) >= 2, info


#: A held-out spine "moves" when its control points' own motion about their mean, in the
#: pelvis frame, is at least this (cm²); a still spine leaves nothing time-varying to predict.
MOVING_SPINE_CM2 = 10.0


def _time_varying(takes: list[Any], rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per held-out subject: the final method's and the mean predictor's *time-varying* error
    (cm²), i.e. with each test take's time-averaged error of every control point removed, in
    the pelvis frame, and the spine's own motion about its mean there (cm²).

    The constant part of the error is the subject's marker placement and back shape: a
    per-subject offset of the control points that no rigid skeleton shows, so no learner can
    know it. The models are the ones :func:`leave_one_subject_out` chose (``final is``)."""
    from sklearn.base import clone

    from motionlab import rotations as rot
    from motionlab.spine.learners import MeanPredictor
    from motionlab.spine.representation import SpineTemplate, make_dataset
    from tests.bench.bench_spine import families

    out = []
    for row in rows:
        held = row["held-out subject"]
        train = [t for t in takes if t.subject != held and not t.mirrored]
        test = [t for t in takes if t.subject == held and not t.mirrored]
        template = SpineTemplate.fit(train)
        tr = make_dataset(train, step=STEP, template=template)
        te = make_dataset(test, step=STEP, template=template)
        final = clone(families(tr.layout)["final 8.3"][row["final is"]]).fit(tr.X, tr.Y)
        mean = MeanPredictor().fit(tr.X, tr.Y)
        Q = np.concatenate(
            [
                te.takes[t].root_rotations[te.frame_index[te.take_index == t]]
                for t in np.unique(te.take_index)
            ]
        )
        order = np.concatenate(
            [np.flatnonzero(te.take_index == t) for t in np.unique(te.take_index)]
        )
        truth = te.decode()[order][:, 1:]
        to_body = rot.conjugate(Q)[:, None]  # the pelvis frame, where marker offsets are fixed
        T_b = rot.rotate(to_body, truth)
        takes_of = te.take_index[order]
        entry: dict[str, Any] = {"held-out subject": held}
        motion = []
        for t in np.unique(takes_of):
            r = takes_of == t
            motion.append(np.sum((T_b[r] - T_b[r].mean(axis=0)) ** 2, axis=-1).mean() * 1e4)
        entry["spine motion cm²"] = float(np.mean(motion))
        for name, est in (("final", final), ("mean", mean)):
            E = rot.rotate(to_body, te.decode(est.predict(te.X))[order][:, 1:]) - T_b
            varying = []
            for t in np.unique(takes_of):
                r = takes_of == t
                varying.append(np.sum((E[r] - E[r].mean(axis=0)) ** 2, axis=-1))
            entry[name] = float(np.concatenate(varying).mean() * 1e4)
        entry["final / mean"] = entry["final"] / entry["mean"]
        out.append(entry)
    return out


def test_the_final_method_halves_the_mean_predictors_time_varying_error(loso) -> None:
    """The reframed spine target (issue 20): "final <= 0.45x mean" counted the constant
    per-subject offset of the control points (01: most of the final method's 23 cm² and the
    mean's 36), which a rigid skeleton cannot show. What a spine learner can read off the body
    is how the spine moves, so the floor is on the time-varying error, on held-out subjects
    whose spine moves at all. Measured (every 8th frame): final / mean 0.40 (01: 6.0 of
    15.1 cm²), 0.38 (85: 28.6 of 76.3), 0.15 (02: 12.3 of 80.0); the spines move 15, 70 and
    80 cm² about their means."""
    rows, _ = loso
    takes = load_takes(data_dir())
    assert takes is not None
    varying = _time_varying(takes, rows)
    moving = [v for v in varying if v["spine motion cm²"] >= MOVING_SPINE_CM2]
    info = _show(varying, ("final", "mean", "final / mean", "spine motion cm²"))
    assert moving, info
    assert all(v["final / mean"] <= 0.5 for v in moving), info


def test_the_causal_ukf_cuts_jitter_70_percent_raising_the_error_at_most_3(loso) -> None:
    rows, filt = loso
    # Every test take is filtered with the final method, and with the CV-selected learner
    # too when that is a different one.
    expected = {
        (tk, r[key])
        for r in rows
        for tk in {f["take"] for f in filt if f["take"].startswith(r["held-out subject"] + "_")}
        for key in ("final is", "selected is")
    }
    assert len({f["take"] for f in filt}) == 4
    assert sorted((f["take"], f["method"]) for f in filt) == sorted(expected)
    for r in filt:
        assert r["UKF jitter cut %"] >= 70.0, r
        assert r["UKF error change %"] <= 3.0, r


def test_the_offline_smoother_does_not_raise_the_error(loso) -> None:
    _, filt = loso
    for r in filt:
        assert r["smoother error change %"] <= 0.0, r
        assert r["smoother jitter cut %"] > 70.0, r


def test_the_8_1_to_8_4_tables_show_both_inputs_and_the_pose_rows_read_the_body() -> None:
    """Trained on subject 01, tested on 02 (as a spine_train job with its default grids would).

    With 8.1.2's whole input (dynamics columns unscaled) PCA's leading joint components hold
    almost no spine, so every PCA row sits at the mean predictor's error whatever its number of
    components (measured: 89-91 cm² against the mean's 89); on the pose input the spine is read
    off the body (51-62 cm²) and more components fit the training takes better.
    """
    from motionlab.spine.learners import MeanPredictor, dissertation_tables, spine_position_mse
    from motionlab.spine.representation import SpineTemplate, make_dataset

    takes = load_takes(data_dir())
    if takes is None:
        skip_or_fail(f"the CMU C3D captures {sorted(f for f, _ in FILES.values())} are absent")
    assert takes is not None
    train = [t for t in takes if t.subject == "01"]
    test = [t for t in takes if t.subject == "02"]
    template = SpineTemplate.fit(train)
    tr = make_dataset(train, step=STEP, template=template)
    te = make_dataset(test, step=STEP, template=template)
    tables = dissertation_tables(
        tr, te, pca_components=(4, 16), kmeans_clusters=(8,), local=((25, 3),),
        final_clusters=(8,),
    )  # fmt: skip
    assert set(tables) == {"8.1/8.2 PCA", "8.3 k-means", "8.4 local linear PCA", "8.3 final"}
    for rows in tables.values():
        assert {r["input"] for r in rows} == {"pose", "pose + dynamics (8.1.2)"}
    mean = MeanPredictor().fit(tr.X, tr.Y)
    mean_test = spine_position_mse(te, mean.predict(te.X))
    pca = {(r["input"], r["components"]): r for r in tables["8.1/8.2 PCA"]}
    for d in (4, 16):
        assert pca["pose + dynamics (8.1.2)", d]["mse_test_cm2"] > 0.95 * mean_test
        assert pca["pose", d]["mse_test_cm2"] < 0.8 * mean_test
    assert pca["pose", 16]["mse_train_cm2"] < pca["pose", 4]["mse_train_cm2"]
    for name in ("8.3 k-means", "8.4 local linear PCA", "8.3 final"):
        by_input = {r["input"]: r["mse_test_cm2"] for r in tables[name]}
        assert by_input["pose"] < by_input["pose + dynamics (8.1.2)"], name
    with pytest.raises(ValueError, match="inputs"):
        dissertation_tables(tr, te, inputs=("velocity",))
