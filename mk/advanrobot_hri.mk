# advanrobot_hri: the web interface's server: tests and the load benchmark (issue 7).
.PHONY: test-hri bench-hri

test-hri: $(STAMP) ## advanrobot_hri: unit tests and tests/integration/hri (roslibpy client, auth, schemathesis fuzz; ~2 min)
	@$(RUN) python -m pytest src/advanrobot_hri/test tests/integration/hri -q --ignore=src/advanrobot_hri/test/e2e

bench-hri: $(STAMP) ## HRI server load: 20 websocket clients (one slow) for 10 min of sim time at 5x -> out/bench/hri.json
	@$(RUN) python bench/hri.py
