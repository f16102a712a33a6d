# Targets of goal_dispatcher and goal_profiler (issue 5, thesis 4.3.1).
.PHONY: test-waypoints test-waypoints-unit

test-waypoints-unit: $(STAMP) ## unit tests of goal_dispatcher and goal_profiler (seconds, no ROS master)
	@$(RUN) python -m pytest src/goal_dispatcher src/goal_profiler -q

test-waypoints: $(STAMP) ## unit + integration tests of the waypoint packages (fake move_base, demo_store sim)
	@$(RUN) python -m pytest src/goal_dispatcher src/goal_profiler tests/integration/waypoints -q
