"""Unknown names say what was meant: keys, surfaces, contact models, quality functions, metrics."""

from __future__ import annotations

import difflib

import pytest

from graspplan.errors import SpecError
from graspplan.evaluate import metric_names
from graspplan.quality import names as registry_names
from graspplan.spec import Job, parse_job
from graspplan.spec.suggest import choices_at, did_you_mean, keys_at, unknown_key, unknown_name

from conftest import sphere_job


def message(data) -> str:
    with pytest.raises(SpecError) as caught:
        parse_job(data, "job.yaml")
    return str(caught.value)


def test_a_misspelt_search_key_suggests_the_key():
    data = sphere_job()
    data["search"] = {"strats": 3}
    assert message(data) == "job.yaml: search.strats: unknown key (did you mean 'starts'?)"


def test_a_key_like_none_lists_the_section_keys():
    data = sphere_job()
    data["search"] = {"zzz": 3}
    assert message(data) == (
        "job.yaml: search.zzz: unknown key (known keys: starts, seed, initial, max_iterations, tolerance, method, gap, time_limit)"
    )


def test_an_unknown_key_with_a_bracket_is_named_not_taken_for_a_union_branch():
    # pydantic names union branches with brackets; a user's key "[" (found by tests/test_fuzz_jobs.py)
    # is still the unknown key, named in one line (it raised an IndexError)
    data = sphere_job()
    data["["] = None
    assert message(data).startswith("job.yaml: [: unknown key (known keys: object, contacts,")
    data = sphere_job()
    data["search"] = {"a[1]": 3}
    assert message(data).startswith("job.yaml: search.a[1]: unknown key")


def test_an_unknown_surface_lists_the_surfaces_and_suggests_the_closest():
    data = sphere_job()
    data["object"] = {"spere": {"radius": 1.0}}
    assert message(data) == (
        "job.yaml: object.spere: unknown surface (did you mean 'sphere'?; "
        "known surfaces: sphere, ellipsoid, superquadric, mesh, csg)"
    )


def test_a_misspelt_top_level_key_is_named_before_the_key_it_leaves_missing():
    data = sphere_job()
    data["objet"] = data.pop("object")
    assert message(data) == "job.yaml: objet: unknown key (did you mean 'object'?)"


def test_nested_sections_know_their_keys():
    data = sphere_job()
    data["object"] = {"mesh": {"path": "part.stl", "smoothing": {"iteratons": 4}}}
    assert message(data) == "job.yaml: object.mesh.smoothing.iteratons: unknown key (did you mean 'iterations'?)"


def test_a_misspelt_contact_model_suggests_the_model():
    data = sphere_job()
    data["contacts"]["model"] = "pcfw"
    assert message(data) == "job.yaml: contacts.model: Input should be 'fpc', 'pcwf' or 'sfce' (got 'pcfw'; did you mean 'pcwf'?)"


def test_unknown_quality_and_metric_names_suggest_the_closest_registered_name(tmp_path):
    from graspplan.problem import build_problem

    data = sphere_job(quality="max_transfr")
    with pytest.raises(SpecError) as caught:
        build_problem(parse_job(data, "job.yaml"), "job.yaml")
    text = str(caught.value)
    assert text.startswith("job.yaml: quality: unknown quality function 'max_transfr' (did you mean 'max_transfer'?; one of: ")
    assert text.endswith(", ".join(registry_names()) + ")")
    with pytest.raises(SpecError) as caught:
        metric_names(["fc_margn"], [])
    assert "unknown metric 'fc_margn' (did you mean 'fc_margin'?; one of: " in str(caught.value)


def test_the_suggestions_are_difflibs_over_the_allowed_names_only():
    allowed = keys_at(Job, ("search",))
    assert allowed == ["starts", "seed", "initial", "max_iterations", "tolerance", "method", "gap", "time_limit"]
    for typo in ("strats", "sed", "tolerence", "max_iteration", "qqq"):
        expected = difflib.get_close_matches(typo, allowed, n=1)
        assert did_you_mean(typo, allowed) == (f" (did you mean {expected[0]!r}?)" if expected else "")
    # the object section's keys are the surfaces; a choice's values come from its Literal
    assert keys_at(Job, ("object",)) == ["sphere", "ellipsoid", "superquadric", "mesh", "csg"]
    assert choices_at(Job, ("contacts", "model")) == ["fpc", "pcwf", "sfce"]
    assert choices_at(Job, ("object", "mesh", "smoothing", "method")) == ["taubin", "none"]
    assert choices_at(Job, ("search", "starts")) == []
    assert keys_at(Job, ("nowhere", "at_all")) == []
    assert unknown_key("x", []) == "unknown key"
    assert unknown_name("metric", 3, ["a"]) == "unknown metric 3 (one of: a)"


def test_verify_names_the_contact_model_meant():
    import json
    from pathlib import Path

    from graspplan.verify import verify_result

    root = Path(__file__).resolve().parents[1]
    document = json.loads((root / "tests" / "golden" / "example5_symmetric.json").read_text())
    document["grasps"][0]["contacts"][0]["model"] = "pcfw"
    report = verify_result(document)
    assert not report.ok
    assert "contacts[0].model: unknown contact model 'pcfw' (did you mean 'pcwf'?; one of: fpc, pcwf, sfce)" in report.failure
