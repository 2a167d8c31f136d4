"""Learning quality of the spine engine on real captures (issue 6 acceptance, chapter 8).

Leave one subject out over the CMU C3D captures (01 jumps, 85 breakdance x2, 02 punches):
template base from the training subjects (placed on each take's rigid trunk line), hyper-
parameters by subject-grouped blocked CV on the training subjects only, every learner scored by
the same control-point error in cm². The evaluation is
:func:`tests.bench.bench_spine.leave_one_subject_out` (the benchmark prints the same figures);
here on every 8th frame to stay well under 90 s on one core.

Targets the engine does not meet are strict xfails carrying the numbers measured at the time
(``bench_spine.py``, every 4th frame): if a change makes them pass, the xfail turns red and the
reason must be updated.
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


@pytest.mark.xfail(
    strict=True,
    reason=(
        "final 8.3 / mean measured 0.65 (01), 0.47 (85), 0.28 (02) every 4th frame (0.63, 0.46, "
        "0.27 every 8th); target <= 0.45. Placing the template on each body's rigid trunk line "
        "(SpineAnchors) cut the final method's error by about a quarter on every subject "
        "(01: 30.7 -> 23.3 cm²) but the mean predictor gained too (40.7 -> 36.1). Most of 01's "
        "remaining error is a constant offset per marker (T10 and RBAC placement): removing "
        "each test take's mean output error, which no method can know, would leave 15 cm² of "
        "the mean's 36 and 9 of the final method's 23. With left/right mirror augmentation of "
        "the training takes 0.57 (01) and 0.42 (85)"
    ),
)
def test_the_final_method_is_at_most_045_of_the_mean_predictor(loso) -> None:
    rows, _ = loso
    info = _show(rows, ("final 8.3", "mean"))
    assert all(r["final / mean"] <= 0.45 for r in rows), info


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
