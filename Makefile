# Two entry points (README quick start): `make demo` runs the main job on its default,
# `make test` runs the test suite. Both create .venv and install the package first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test install clean

# setuptools' notice that an editable install maps folders (informational) is not printed.
$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	PYTHONWARNINGS='ignore:Editable installation' $(BIN)/python -m pip install --quiet -e '.[test,dask,fast,bench,robots]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/locosoil demo

test: $(STAMP)
	$(BIN)/python -m pytest

clean:
	rm -rf $(VENV) results *.egg-info
