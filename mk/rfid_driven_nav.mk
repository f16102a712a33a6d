# rfid_driven_nav: benchmark and the thesis section 5.2 experiments in the simulator.
.PHONY: bench-nav experiment-nav-verify experiment-nav-optimise
NAV_RUNS ?= 7
NAV_SEED ?= 0
NAV_PASSES ?= 4
NAV_RTF ?= 10
NAV_CONFIGS ?=
NAV_EXTRA = $(if $(NAV_CONFIGS),--configs "$(NAV_CONFIGS)") --reuse out/bench/nav_experiments/nav_verify.json

bench-nav: $(STAMP) ## rfid_driven_nav: core / node reads per second, decision latency, memory -> out/bench/nav.json
	@$(RUN) python bench/nav/bench_nav.py

experiment-nav-verify: $(STAMP) ## rfid_driven_nav: thesis 5.2.2, configurations A/B/C on library_aisle (NAV_RUNS=7 NAV_SEED=0)
	@$(RUN) python bench/nav/experiment_nav.py verify --runs $(NAV_RUNS) --seed $(NAV_SEED) --passes $(NAV_PASSES) --rtf $(NAV_RTF)

experiment-nav-optimise: $(STAMP) ## rfid_driven_nav: thesis 5.2.3, pairs (1,0)..(32,16) and auto on library_aisle (NAV_CONFIGS='auto,(16,8)')
	@$(RUN) python bench/nav/experiment_nav.py optimise --runs $(NAV_RUNS) --seed $(NAV_SEED) --passes $(NAV_PASSES) --rtf $(NAV_RTF) $(NAV_EXTRA)
