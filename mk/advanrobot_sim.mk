# advanrobot_sim: the simulator benchmark and tests (issue 3).
.PHONY: bench-sim test-sim

bench-sim: $(STAMP) ## simulator: real-time factor, reads/s and CPU share per world (core) + one ROS run -> out/bench/sim.json
	@$(RUN) python bench/sim.py

test-sim: $(STAMP) ## advanrobot_sim unit tests and the simulator integration tests (tests/integration/sim)
	@$(RUN) python -m pytest src/advanrobot_sim tests/integration/sim -q
