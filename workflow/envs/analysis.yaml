# The software every rule runs with: the project's pinned environment.
# Used only with `--software-deployment-method conda`; `make run` uses the .venv
# built from the same requirements.lock.
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r ../../requirements.lock
      - -e ../..
