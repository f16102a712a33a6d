# advanrobot_hri web page (issue 7, HRI-W): the page's unit tests and its end-to-end tests in headless Chromium.
.PHONY: test-hri-web hri-web-deps

hri-web-deps: ## install the page's npm dependency (roslib, pinned in src/advanrobot_hri/web/package-lock.json)
	@npm ci --prefix src/advanrobot_hri/web --no-audit --no-fund

test-hri-web: $(STAMP) ## the page: node unit tests + Playwright end-to-end tests against the simulator (~2 min; screenshots in out/test-artifacts/hri/)
	@$(RUN) python -m pytest src/advanrobot_hri/test/e2e -q
