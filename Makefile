# Two commands set everything up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench clean firmware

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,record,cluster]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/agritwin run scenarios/quickstart.yaml --out runs/quickstart

test: $(STAMP)
	$(BIN)/python -m pytest -q -n auto --dist loadfile --durations=15

bench: $(STAMP)
	$(BIN)/agritwin bench sim
	$(BIN)/agritwin bench perception

# The board's sketch for the Mega 2560 and the simavr harness that runs it (Debian: gcc-avr avr-libc
# arduino-core-avr libsimavr-dev), into firmware/build/; prints flash and RAM use.
firmware:
	$(MAKE) -C firmware

clean:
	rm -rf $(VENV) runs .pytest_cache firmware/build
