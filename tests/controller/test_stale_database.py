"""The controller says why a cached database is not used when one exists for the same plant, model and design
under other code (node.stale_database_reason): the user otherwise sees an identification start again."""
import json

import pytest

pytest.importorskip("bvi_ros.wire")


def _write(folder, name, plant_key, model="torsion_only", design=None):
    (folder / f"{name}.json").write_text(json.dumps({"plant_key": plant_key, "model": model,
                                                      "meta": {"design": design or {"n_inputs": 8, "a": [1, 2]}}}))


def test_a_database_of_other_code_is_named_and_others_are_not(tmp_path):
    """Mutations: any database named (another plant, model or design), the matching stem itself named, the
    code digests left out of the line."""
    from bvi_atr_controller.node import stale_database_reason
    folder = tmp_path / "identification"
    folder.mkdir()
    design = {"n_inputs": 8, "a": (1, 2)}  # tuples as the design gives them; lists after JSON
    stem = folder / "new"
    key = "rotor-abc@code-2222"
    assert stale_database_reason(stem, key, "torsion_only", design) == ""
    _write(folder, "other_plant", "rotor-xyz@code-1111")
    _write(folder, "other_model", "rotor-abc@code-1111", model="full")
    _write(folder, "other_design", "rotor-abc@code-1111", design={"n_inputs": 16, "a": [1, 2]})
    _write(folder, "new", key)
    assert stale_database_reason(stem, key, "torsion_only", design) == ""
    _write(folder, "old", "rotor-abc@code-1111")
    why = stale_database_reason(stem, key, "torsion_only", design)
    assert why.startswith(f"cached database {folder / 'old'} is for this plant but other code (1111, now 2222")
    assert why.endswith("identifying again") and "\n" not in why
