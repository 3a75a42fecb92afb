# Optional: `pre-commit install` runs the checks of .ci/run on every commit, with the versions
# pinned in pyproject's test extra: both hooks run in the project's environment (language:
# system), where bash scripts/setup.sh installed ruff, mypy, the stubs mypy reads and the package.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: .venv/bin/ruff check
        language: system
        types: [python]
      - id: mypy
        name: mypy
        entry: .venv/bin/mypy
        language: system
        types: [python]
        pass_filenames: false  # pyproject's [tool.mypy] names the files (strict modules need the whole package)
