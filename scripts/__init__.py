"""Generator scripts, run from the repository root as modules (no ``sys.path`` set-up needed):

    python -m scripts.regenerate_goldens [WORD ...]   # tests/golden/*.json from the example configs
    python -m scripts.make_pictures [WORD ...]        # docs/images/ from the example configs
    python -m scripts.make_meshes [--only NAME ...]   # the generated meshes in meshes/

``scripts.goldens`` says which config each golden file comes from and how its document is made;
tests/test_golden.py compares against the same definitions. The shell scripts ``lock`` and
``check-latest`` beside these pin and try the dependencies (README, "Dependencies").
This package is not installed with graspplan, and graspplan never imports it.
"""
