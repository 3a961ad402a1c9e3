"""The mutation list stays plantable: each mutation's text occurs exactly once in its file and
every test it names exists, so that a refactoring cannot turn the harness (run.py, `make
mutate`) into a list of no-ops. The harness itself is too slow for every CI run."""
import ast
import re

import pytest

from mutation.mutations import MUTATIONS
from mutation.run import ROOT, check_mutation

IDS = [m["id"] for m in MUTATIONS]


def test_ids_are_unique():
    assert len(IDS) == len(set(IDS))


@pytest.mark.parametrize("m", MUTATIONS, ids=IDS)
def test_mutation_can_be_planted(m):
    assert check_mutation(m) == []
    assert m["why"], "say what the mutation breaks"
    assert all((ROOT / f"paramfiles/setups/{s}.mk").exists() for s in m["setups"])


def _pytest_node_exists(node):
    path, _, rest = node.partition("::")
    if not (ROOT / path).exists():
        return False
    if not rest:
        return True
    name = re.split(r"[\[:]", rest)[0]
    tree = ast.parse((ROOT / path).read_text())
    return any(isinstance(n, (ast.FunctionDef, ast.ClassDef)) and n.name == name for n in ast.walk(tree))


@pytest.mark.parametrize("m", MUTATIONS, ids=IDS)
def test_named_tests_exist(m):
    for t in m["tests"]:
        if t.startswith("unit:"):
            binary = t[5:].split("@")[0].split(":")[0]
            assert (ROOT / f"tests/unit/{binary}.cpp").exists(), t
        else:
            assert _pytest_node_exists(t), t


def test_planting_changes_exactly_one_place(tmp_path):
    m = MUTATIONS[0]
    text = (ROOT / m["file"]).read_text()
    mutated = text.replace(m["find"], m["replace"])
    assert mutated != text
    assert len(mutated) - len(text) == len(m["replace"]) - len(m["find"])
