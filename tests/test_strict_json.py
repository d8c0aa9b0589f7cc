"""``strict_json``: what every ``--json`` writes is RFC 8259 JSON, however its values are nested.

Non-finite numbers anywhere (dict, list, tuple, numpy array, numpy scalar, at any depth)
become ``null`` with their JSON pointer and their value under ``"undefined"``; numpy values
become plain numbers; the finite rest is unchanged.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from purl_gym_agents.common.rollout import strict_json


def _strict(text: str) -> dict:
    """Parse as a strict parser would: NaN / Infinity / -Infinity are refused."""
    def refuse(constant: str) -> None:
        raise ValueError(f"non-standard JSON constant {constant}")

    return json.loads(text, parse_constant=refuse)


def test_non_finite_values_at_any_depth_are_null_with_their_pointer():
    report = {
        "pair": (1.5, math.nan),
        "nested": {"rows": [(0.0, (math.inf, 2)), [-math.inf]]},
        "array": np.array([[1.0, np.nan], [np.inf, 4.0]]),
        "scalars": (np.float64(np.nan), np.float32(-np.inf), np.float32(0.5)),
        "fine": 3,
    }
    assert _strict(strict_json(report)) == {
        "pair": [1.5, None],
        "nested": {"rows": [[0.0, [None, 2]], [None]]},
        "array": [[1.0, None], [None, 4.0]],
        "scalars": [None, None, 0.5],
        "fine": 3,
        "undefined": {
            "/pair/1": "NaN",
            "/nested/rows/0/1/0": "Infinity",
            "/nested/rows/1/0": "-Infinity",
            "/array/0/1": "NaN",
            "/array/1/0": "Infinity",
            "/scalars/0": "NaN",
            "/scalars/1": "-Infinity",
        },
    }


def test_numpy_scalars_and_arrays_become_plain_numbers():
    report = {"count": np.int64(7), "flag": np.bool_(True), "mean": np.float32(0.25),
              "ints": np.arange(3), "empty": np.zeros((0, 2)), "tuple_of_arrays": (np.ones(2),)}
    text = strict_json(report, indent=2)
    assert _strict(text) == {"count": 7, "flag": True, "mean": 0.25, "ints": [0, 1, 2],
                             "empty": [], "tuple_of_arrays": [[1.0, 1.0]]}
    assert "undefined" not in text
    assert text.startswith("{\n  ")  # indent is passed through


def test_none_stays_null_without_an_undefined_entry():
    assert _strict(strict_json({"steps_to_success": None, "rows": (None, 1.0)})) == \
        {"steps_to_success": None, "rows": [None, 1.0]}


def test_the_report_itself_is_not_changed():
    report = {"rows": [math.nan, (1.0, math.inf)], "array": np.array([np.nan])}
    strict_json(report)
    assert math.isnan(report["rows"][0]) and report["rows"][1] == (1.0, math.inf)
    assert isinstance(report["array"], np.ndarray) and np.isnan(report["array"][0])


def test_a_value_json_has_no_form_for_is_a_type_error():
    with pytest.raises(TypeError):
        strict_json({"when": object()})
