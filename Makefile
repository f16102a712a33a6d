# advanrobot workspace. `make help` lists the targets.
SHELL := /bin/bash
.DEFAULT_GOAL := help
RUN := tools/run
STAMP := .venv/.setup-stamp
BUILD_INPUTS := tools/debian-packages.txt requirements.txt tools/setup.sh src/advanrobot_hri/web/package-lock.json \
  $(shell find src -name package.xml -o -name CMakeLists.txt -o -name setup.py \
          -o -name '*.msg' -o -name '*.srv' -o -name '*.action' -o -name '*.cfg' 2>/dev/null)
PYTEST_ARGS ?=

.PHONY: help setup test test-unit test-integration test-py38 lint demo bench clean

help: ## list the targets with one line each
	@grep -hE '^[a-zA-Z_-]+:.*## ' $(MAKEFILE_LIST) | sort | \
	  awk 'BEGIN {FS = ":.*## "}; {printf "  %-18s %s\n", $$1, $$2}'

$(STAMP): $(BUILD_INPUTS)
	@bash tools/setup.sh
	@touch $(STAMP)

setup: ## install Debian packages, make .venv, install PyPI pins, build the workspace (idempotent)
	@bash tools/setup.sh
	@touch $(STAMP)

lint: $(STAMP) ## ruff on all Python code and catkin_lint on every package
	@$(RUN) bash tools/lint.sh

test: $(STAMP) ## the whole suite: lint, unit and integration tests, with a summary
	@$(RUN) bash tools/test.sh all $(PYTEST_ARGS)

test-unit: $(STAMP) ## unit tests only (no ROS master)
	@$(RUN) bash tools/test.sh unit $(PYTEST_ARGS)

test-integration: $(STAMP) ## integration tests only (private ROS master, simulator)
	@$(RUN) bash tools/test.sh integration $(PYTEST_ARGS)

test-py38: $(STAMP) ## unit tests and node imports on Python 3.8 (ROS Noetic's), with constraints-py38.txt
	@$(RUN) bash tools/test_py38.sh $(PYTEST_ARGS)

demo: $(STAMP) ## the main job: a whole simulated store inventory and location study (NAV=real: the real navigation nodes)
	@ADVANROBOT_CALLER_PREFIX_PATH="$${CMAKE_PREFIX_PATH:-}" $(RUN) bash tools/demo.sh

clean: ## remove build products (build/, devel/, out/test-results); keeps .venv
	rm -rf build devel build.log out/test-results

# Package-specific targets (benchmarks, experiments) live in mk/<package>.mk.
-include mk/*.mk

bench: $(STAMP) ## every benchmark (the demo, simulator, its readers vs Table 5.4, navigation control, QR, location, assessment, web interface), then docs/benchmarks.md
	$(MAKE) bench-sim bench-nav bench-qr bench-location bench-assessment-quick bench-hri bench-demo
	@$(RUN) python bench/sim_rfid.py --runs 5
	@$(RUN) python tools/benchmarks.py
