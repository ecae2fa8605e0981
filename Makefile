# The two commands: `make demo` and `make test` do all set-up themselves.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test bench conformance golden fuzz clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/appear demo -o appear-demo

test: $(STAMP)
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	@for b in benchmarks/bench_*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

conformance: $(STAMP)
	$(BIN)/python -m tools.conformance
	$(BIN)/python -m tools.binary_conformance
	$(BIN)/python -m tools.replay

# 10^5 seeded fuzz cases over the readers (25,000 per group); CI runs a small share in `make test`;
# and 25,000 mutated binary profiles (tests/test_fuzz_binary.py; APPEAR_FUZZ_DUMP=DIR keeps failing cases)
fuzz: $(STAMP)
	APPEAR_FUZZ_CASES=25000 $(BIN)/python -m pytest -q -s -p no:cacheprovider tests/test_fuzz_readers.py \
		tests/test_fuzz_binary.py
	APPEAR_PROPERTY_EXAMPLES=100000 $(BIN)/python -m pytest -q -s -p no:cacheprovider tests/test_calc_property.py

golden: $(STAMP)
	$(BIN)/python -m tests.golden regenerate

clean:
	rm -rf $(VENV) appear-demo .pytest_cache
