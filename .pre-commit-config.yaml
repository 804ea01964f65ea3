# `pip install pre-commit && pre-commit install`: `ruff check` (the rules of pyproject.toml [tool.ruff]) on every
# commit, with the ruff of the environment (`pip install -e '.[test]'`), the one .ci/run runs.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: ruff check --force-exclude
        language: system
        types: [python]
