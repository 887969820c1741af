"""Design matrix of the stop classifiers: paper discretisation, history slots, validation."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from graspprim.models.errors import DatasetColumnsError, ModelsError
from graspprim.models.features import (
    GROUP_FEATURES,
    CurrentGroup,
    design_matrix,
    feature_names,
    history_of,
    n_current_features,
)
from graspprim.models.synthetic import synthetic_groups


@pytest.fixture(scope="module")
def groups() -> pd.DataFrame:
    return synthetic_groups(n_episodes=8, n_frames=80)


def test_group_features_are_the_papers_discretisation() -> None:
    """M one-hot, 8 tactile bits, 8 suction bits, A in 36 bins: 20 columns."""
    assert GROUP_FEATURES[:3] == ["M_1", "M_2", "M_3"] and GROUP_FEATURES[-1] == "A_bin"
    assert n_current_features() == len(GROUP_FEATURES) == 20


def test_shapes_and_names(groups: pd.DataFrame) -> None:
    """X has 20 + 21 k float32 columns named by feature_names; y and episodes align."""
    X, y, ep = design_matrix(groups, history=3)
    assert X.dtype == np.float32 and X.shape == (len(groups), 20 + 21 * 3) == (len(groups), len(feature_names(3)))
    assert y.dtype == np.int64 and ep.dtype == np.int64 and len(y) == len(ep) == len(X)
    assert history_of(X.shape[1]) == 3
    assert np.array_equal(y, groups.sort_values(["episode_index", "group_index"])["stop"].to_numpy())


def test_history_slots_hold_previous_groups_of_same_episode(groups: pd.DataFrame) -> None:
    """Lag j is the current block of row i - j in the same episode, zero and invalid before the start."""
    X, _, ep = design_matrix(groups, history=2)
    f = 20
    for i in range(len(X)):
        for j in (1, 2):
            block = X[i, f + 21 * (j - 1): f + 21 * j]
            if i - j >= 0 and ep[i - j] == ep[i]:
                assert block[-1] == 1.0 and np.array_equal(block[:f], X[i - j, :f])
            else:
                assert block[-1] == 0.0 and not block[:f].any()


def test_one_hot_and_bits(groups: pd.DataFrame) -> None:
    """Exactly one M column is set and it matches M; switches are 0/1; A_bin within 0..35."""
    X, _, _ = design_matrix(groups, history=0)
    df = groups.sort_values(["episode_index", "group_index"])
    assert np.array_equal(X[:, :3].argmax(1) + 1, df["M"].to_numpy()) and np.all(X[:, :3].sum(1) == 1)
    assert set(np.unique(X[:, 3:19])) <= {0.0, 1.0}
    assert X[:, 19].min() >= 0 and X[:, 19].max() <= 35


def test_shuffled_input_gives_sorted_rows(groups: pd.DataFrame) -> None:
    """Row order is episode then group whatever the input order."""
    a = design_matrix(groups, 2)
    b = design_matrix(groups.sample(frac=1.0, random_state=0), 2)
    assert all(np.array_equal(u, v) for u, v in zip(a, b, strict=True))


@pytest.mark.parametrize(("mutate", "match"), [
    (lambda g: g.drop(columns=["T3"]), "T3"),
    (lambda g: g.assign(A_bin=g["A_bin"].astype(str)), "A_bin"),
    (lambda g: g.assign(M=7), "'M'"),
    (lambda g: g.assign(A_bin=40), "A_bin"),
    (lambda g: g.assign(stop=2), "stop"),
])
def test_bad_tables_name_the_column(groups: pd.DataFrame, mutate, match: str) -> None:
    """Missing columns, wrong dtypes and out-of-range values raise DatasetColumnsError naming the column."""
    with pytest.raises(DatasetColumnsError, match=match):
        design_matrix(mutate(groups.copy()))


def test_errors_derive_from_package_root() -> None:
    """DatasetColumnsError is a ModelsError (and a GraspPrimError)."""
    from graspprim.errors import GraspPrimError

    assert issubclass(DatasetColumnsError, ModelsError) and issubclass(ModelsError, GraspPrimError)


def test_current_group_slices_front_columns(groups: pd.DataFrame) -> None:
    """CurrentGroup keeps the 20 current columns and checks the width at transform time."""
    X, _, _ = design_matrix(groups, history=2)
    cg = CurrentGroup().fit(X)
    assert np.array_equal(cg.transform(X), X[:, :20])
    assert list(cg.get_feature_names_out()) == GROUP_FEATURES
    with pytest.raises(DatasetColumnsError, match="columns"):
        cg.transform(X[:, :30])
    with pytest.raises(DatasetColumnsError):
        history_of(25)


def test_package_exports_resolve() -> None:
    """Every name in graspprim.models.__all__ resolves (lazily)."""
    import graspprim.models as models

    for name in models.__all__:
        assert getattr(models, name) is not None
