import json

import pytest
import yaml
from visgrasp_sim.bench_soft import parse_variant, solver_products_per_step, variant_catalogue

from visgrasp_sim import catalogue as cat


def test_variant_changes_parse():
    assert parse_variant("default") == {}
    assert parse_variant("damping=0.005") == {"damping": 0.005}
    assert parse_variant("cells=4x4x2+damping=0") == {"cells": [4, 4, 2], "damping": 0.0}


@pytest.mark.parametrize("text", ["damping", "stiffness=3", "cells=4xa"])
def test_bad_variant_is_a_clear_error(text):
    with pytest.raises(ValueError):
        parse_variant(text)


def test_variant_catalogue_changes_only_its_copy():
    with open(cat.DEFAULT_CATALOGUE) as handle:
        raw = yaml.safe_load(handle)

    def settings(data):
        return data["soft_material_mapping"]["damping"], data["objects"]["mozzarella"]["cells"]

    before = settings(raw)
    changed = variant_catalogue(raw, "mozzarella", {"damping": 0.0, "cells": [4, 4, 2]})
    spec = changed.get("mozzarella")
    assert changed.material(spec)[2] == 0.0
    assert spec.params["cells"] == [4, 4, 2]
    assert (
        raw["soft_material_mapping"]["damping"],
        raw["objects"]["mozzarella"]["cells"],
    ) == before
    default = cat.Catalogue(raw)
    assert default.material(default.get("mozzarella"))[2] == before[0]


def _trace(path, scopes):
    events = []
    for t, name in enumerate(scopes):
        events += [
            {"ph": "B", "name": name, "ts": 2 * t},
            {"ph": "E", "name": name, "ts": 2 * t + 1},
        ]
    path.write_text(json.dumps({"traceEvents": events}))
    return str(path)


def test_solver_products_are_counted_per_conjugate_residual_solve(tmp_path):
    # Two steps: one solve of 5 products, one of 3; the client's numbered scopes do not count.
    scopes = ["b3SubmitClientCommand12", "CRSolve"] + ["multiply"] * 5 + ["CRSolve"]
    scopes += ["multiply"] * 3 + ["performDiscreteCollisionDetection"]
    assert solver_products_per_step(_trace(tmp_path / "a.json", scopes)) == 4.0
    assert solver_products_per_step(_trace(tmp_path / "b.json", ["stepSimulation"])) is None
