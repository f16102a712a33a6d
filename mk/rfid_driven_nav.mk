# rfid_driven_nav: benchmark (and, later, the §5.2 experiments).
.PHONY: bench-nav

bench-nav: $(STAMP) ## rfid_driven_nav: core / node reads per second, decision latency, memory -> out/bench/nav.json
	@$(RUN) python bench/nav/bench_nav.py
