"""Certificates: every one the tool emits re-checked by verify; the epsilon lower bounds are below
brute-force upper estimates of the exact epsilons; tampering is caught; verify imports no solver."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from graspplan.certificates import certify
from graspplan.cones import project, slice_support
from graspplan.contacts import ContactSet, grasp_map
from graspplan.evaluate import evaluate_job
from graspplan.result import to_json
from graspplan.spec import parse_job
from graspplan.verify import check_certificate, verify_result
from margin_helpers import contacts_with, ellipsoid_contacts

ROOT = Path(__file__).resolve().parents[1]


def _grasp(contacts):
    force_closure, certificate = certify(contacts)
    return force_closure, {"force_closure": force_closure, "certificate": certificate, "metrics": {}}


@pytest.mark.parametrize("model, k", [("pcwf", 3), ("pcwf", 4), ("pcwf", 7), ("sfce", 2), ("sfce", 3), ("fpc", 7), ("fpc", 12)])
def test_random_certificates_are_rechecked_by_verify(rng, model, k):
    seen = set()
    for _ in range(12):
        contacts = ellipsoid_contacts(rng, k, model)
        force_closure, grasp = _grasp(contacts)
        seen.add(force_closure)
        assert check_certificate(contacts, grasp) == ""
    assert seen  # (both kinds appear for most rows; each certificate was checked)


def test_both_kinds_and_every_negative_source_are_checked(rng):
    cases = {
        "force_closure": contacts_with(rng, 4, "pcwf", True),
        "margin_dual": contacts_with(rng, 3, "pcwf", False),
        "no_internal_force": ContactSet.uniform([[1.0, 0, 0]], [[1.0, 0, 0]], "pcwf", 0.5),
        "rank_deficiency": ContactSet.uniform([[1.0, 0, 0], [-1.0, 0, 0]], [[1.0, 0, 0], [-1.0, 0, 0]], "pcwf", 0.5),
    }
    for expected, contacts in cases.items():
        force_closure, grasp = _grasp(contacts)
        certificate = grasp["certificate"]
        assert (certificate.get("source") or certificate["kind"]) == expected
        assert force_closure == (expected == "force_closure")
        assert check_certificate(contacts, grasp) == ""


def _sampled_epsilons(contacts, directions):
    """Upper estimates of the exact epsilons: min over sampled unit directions of the support
    functions (L1: max over contacts of the slice supports; Linf: their sum; L2: |Proj_FC(G^T d)|)."""
    G = grasp_map(contacts)
    l1, linf, l2 = np.inf, np.inf, np.inf
    for d in directions:
        c = G.T @ d
        values = slice_support(contacts, c)[0]
        l1, linf = min(l1, values.max()), min(linf, values.sum())
        l2 = min(l2, np.linalg.norm(project(contacts, c)))
    return {"epsilon_l1": l1, "epsilon_linf": linf, "epsilon_l2": l2}


@pytest.mark.parametrize("model, k", [("pcwf", 3), ("pcwf", 5), ("sfce", 3), ("fpc", 8)])
def test_epsilon_lower_bounds_are_below_the_exact_epsilons(rng, model, k):
    directions = rng.normal(size=(400, 6))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    for _ in range(2):
        contacts = contacts_with(rng, k, model, True)
        force_closure, grasp = _grasp(contacts)
        bounds = grasp["certificate"]["epsilon_lower_bounds"]
        sampled = _sampled_epsilons(contacts, directions)
        for name, bound in bounds.items():
            assert 0 < bound <= sampled[name], name


# -- result files: verify and tampering --------------------------------------------------------
JOB = {
    "object": {"ellipsoid": {"radii": [1.0, 1.0, 3.0]}},
    "contacts": {"count": 3, "model": "pcwf", "mu": 0.5},
    "quality": "min_analytic_center",
    "torque_scale": 1.0,
}
CONTACTS = {
    "grasps": [
        {"contacts": [{"coords": [-0.3205, -0.9924]}, {"coords": [-0.0607, 2.0418]}, {"coords": [0.6420, -1.0602]}]},
        {"contacts": [{"coords": [-0.2684, -0.0820]}, {"coords": [-0.2097, 1.4009]}, {"coords": [0.7099, -1.3849]}]},
    ]
}


@pytest.fixture(scope="module")
def result_document(tmp_path_factory):
    folder = tmp_path_factory.mktemp("certificates")
    path = folder / "contacts.json"
    path.write_text(json.dumps(CONTACTS))
    document = evaluate_job(parse_job(JOB, "job.yaml"), path, "job.yaml")
    return json.loads(to_json(document))  # exactly what a file holds (12 significant digits)


def test_evaluated_result_holds_both_kinds_and_verifies(result_document):
    grasps = result_document["grasps"]
    assert [g["force_closure"] for g in grasps] == [True, False]
    assert grasps[1]["metrics"]["min_analytic_center"] is None and "not force closure" in grasps[1]["reasons"]["min_analytic_center"]
    report = verify_result(result_document)
    assert report.ok and report.checked == 2, report.failure


def _rotate(normal, angle):
    axis = np.cross(normal, [0.0, 0.0, 1.0])
    axis /= np.linalg.norm(axis)
    rotated = np.cos(angle) * np.asarray(normal) + np.sin(angle) * np.cross(axis, normal)
    return (rotated / np.linalg.norm(rotated)).tolist()


TAMPERS = {
    "moved point": (0, lambda g: g["contacts"][0]["point"].__setitem__(0, g["contacts"][0]["point"][0] + 1e-3), "grasps[0]"),
    "changed normal": (0, lambda g: g["contacts"][1].__setitem__("normal", _rotate(g["contacts"][1]["normal"], 1e-3)), "grasps[0]"),
    "non-unit normal": (0, lambda g: g["contacts"][2]["normal"].__setitem__(0, g["contacts"][2]["normal"][0] + 1e-3), "not a unit vector"),
    "edited margin": (0, lambda g: g["metrics"].__setitem__("fc_margin", g["metrics"]["fc_margin"] * 1.01), "fc_margin"),
    "edited certificate margin": (0, lambda g: g["certificate"].__setitem__("margin", g["certificate"]["margin"] * 1.01), "certificate.margin"),
    "edited bound": (0, lambda g: g["certificate"]["epsilon_lower_bounds"].__setitem__("epsilon_l1", g["certificate"]["epsilon_lower_bounds"]["epsilon_l1"] * 1.5), "epsilon_l1"),
    "edited force": (0, lambda g: g["certificate"]["internal_force"][0].__setitem__(0, g["certificate"]["internal_force"][0][0] + 1e-4), "grasps[0]"),
    "flipped flag (positive)": (0, lambda g: g.__setitem__("force_closure", False), "force_closure is False"),
    "flipped flag (negative)": (1, lambda g: g.__setitem__("force_closure", True), "force_closure is True"),
    "edited direction": (1, lambda g: g["certificate"]["direction"].__setitem__(0, g["certificate"]["direction"][0] + 1e-3), "grasps[1]"),
    "moved point (negative)": (1, lambda g: g["contacts"][0]["point"].__setitem__(2, g["contacts"][0]["point"][2] + 1e-3), "grasps[1]"),
    "finite g3 outside force closure": (1, lambda g: g["metrics"].__setitem__("min_analytic_center", 3.0), "min_analytic_center"),
    "edited polar margin": (1, lambda g: g["certificate"]["polar_margin"].__setitem__(0, g["certificate"]["polar_margin"][0] + 1e-3), "polar_margin"),
}


@pytest.mark.parametrize("tamper", sorted(TAMPERS))
def test_verify_rejects_a_tampered_result(result_document, tamper):
    index, change, expected = TAMPERS[tamper]
    document = json.loads(json.dumps(result_document))
    change(document["grasps"][index])
    report = verify_result(document)
    assert not report.ok
    assert f"grasps[{index}]" in report.failure and expected in report.failure, report.failure


def test_verify_imports_no_optimiser_and_no_solver(tmp_path, result_document):
    path = tmp_path / "result.json"
    path.write_text(json.dumps(result_document))
    script = (
        "import sys, json\n"
        "from graspplan.verify import load_result, verify_result\n"
        f"assert verify_result(load_result({str(path)!r})).ok\n"
        "banned = ['clarabel', 'scipy.optimize', 'graspplan.flow', 'graspplan.optimize', 'graspplan.multistart',\n"
        "          'graspplan.quality.margin', 'graspplan.quality.analytic_center', 'graspplan.certificates']\n"
        "print(json.dumps([m for m in banned if m in sys.modules]))\n"
    )
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=ROOT, check=True)
    assert json.loads(run.stdout) == []


@pytest.mark.parametrize("model, k", [("pcwf", 3), ("pcwf", 4), ("pcwf", 7), ("sfce", 3), ("fpc", 8)])
def test_epsilon_lower_bounds_are_below_the_exact_epsilon_metrics(rng, model, k):
    from graspplan import quality

    for _ in range(2):
        contacts = contacts_with(rng, k, model, True)
        force_closure, grasp = _grasp(contacts)
        for name, bound in grasp["certificate"]["epsilon_lower_bounds"].items():
            exact = quality.get(name).evaluate(contacts, gradient=False).value
            assert 0 < bound <= exact * (1 + 1e-9), name


@pytest.mark.parametrize("model, k", [("pcwf", 3), ("pcwf", 4), ("sfce", 2), ("fpc", 7)])
def test_the_worst_direction_at_radius_zero_certifies_without_an_socp_and_decides_as_the_socp(rng, model, k):
    """analyse hands an epsilon's worst direction at r = 0 to certify (source worst_direction, no
    margin SOCP); the decision is the margin SOCP's on every random grasp, each certificate
    verifies, and a direction that is not separating falls back to the SOCP."""
    from graspplan.analysis import analyse

    sources = set()
    for _ in range(10):
        contacts = ellipsoid_contacts(rng, k, model)
        analysis = analyse(contacts, ["epsilon_l1"], brackets="none")
        by_socp, _ = certify(contacts)  # the margin SOCP alone
        assert analysis.force_closure == by_socp
        grasp = {"force_closure": analysis.force_closure, "certificate": analysis.certificate, "metrics": {}}
        assert check_certificate(contacts, grasp) == ""
        sources.add(analysis.certificate.get("source", "force_closure"))
        if analysis.certificate.get("source") == "worst_direction":
            flipped = json.loads(json.dumps(grasp))
            flipped["certificate"]["direction"] = [-v for v in flipped["certificate"]["direction"]]
            assert check_certificate(contacts, flipped) != ""  # -d resists: not a certificate
    assert "worst_direction" in sources or sources == {"force_closure"}
    closed = contacts_with(rng, 4, "pcwf", True)
    assert certify(closed, separating=np.eye(6)[0])[0] is True  # not separating: the SOCP decides
    # two antipodal frictionless contacts: a positive margin (they squeeze) but rank 3; the worst
    # direction at r = 0 is a null vector of G^T, on every polar cone's boundary: the SOCP decides
    squeeze = ContactSet.uniform([[1.0, 0, 0], [-1.0, 0, 0]], [[1.0, 0, 0], [-1.0, 0, 0]], "fpc")
    analysis = analyse(squeeze, ["epsilon_l1", "fc_margin"], brackets="none")
    assert analysis.metrics["fc_margin"] > 0.4 and analysis.certificate["source"] == "rank_deficiency"
    grasp = {"force_closure": False, "certificate": analysis.certificate, "metrics": analysis.metrics}
    assert check_certificate(squeeze, grasp) == ""
    open_ = contacts_with(rng, 3, "pcwf", False)
    force_closure, certificate = certify(open_, separating=np.ones(6))  # a guess: used only if it checks
    assert force_closure is False
    assert check_certificate(open_, {"force_closure": False, "certificate": certificate, "metrics": {}}) == ""
