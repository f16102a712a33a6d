# mission_manager / task_manager: tests and the QR decoding benchmark (issue 6).
.PHONY: test-missions test-missions-quick bench-qr

test-missions: $(STAMP) ## mission_manager + task_manager: unit tests and tests/integration/missions (demo_store run included, ~5 min)
	@$(RUN) python -m pytest src/mission_manager src/task_manager tests/integration/missions -q

test-missions-quick: $(STAMP) ## the same without the slow demo_store run (fakes only, ~2 min)
	@$(RUN) python -m pytest src/mission_manager src/task_manager tests/integration/missions -q -m "not slow"

bench-qr: $(STAMP) ## QR zone decoding: first pass vs two passes over blur / angle / size -> out/bench/mission_manager_qr.json
	@$(RUN) python -m mission_manager.qr_bench
