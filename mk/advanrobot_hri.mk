# advanrobot_hri: the web interface's server: tests and the load benchmark (issue 7).
.PHONY: test-hri test-security bench-hri

test-hri: $(STAMP) ## advanrobot_hri: unit tests and tests/integration/hri (roslibpy client, auth, schemathesis fuzz; ~2 min)
	@$(RUN) python -m pytest src/advanrobot_hri/test tests/integration/hri -q --ignore=src/advanrobot_hri/test/e2e

test-security: $(STAMP) ## the intruder suite (issue 17): every finding replayed against the real hri_server node over its socket (tests/security; also part of `make test`)
	@$(RUN) python -m pytest tests/security -q

bench-hri: $(STAMP) ## HRI server load: 20 websocket clients (one slow) for 10 min of sim time at 5x -> out/bench/hri.json
	@$(RUN) python bench/hri.py
