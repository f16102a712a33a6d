# inventory_assessment: the end-to-end assessment of a simulated store_zones inventory (issue 9).
.PHONY: bench-assessment bench-assessment-quick

bench-assessment: $(STAMP) ## store_zones: simulated robot (RFID model) vs synthetic handheld, HTML report in out/bench/assessment
	@$(RUN) python bench/assessment/store_zones.py --out out/bench/assessment

bench-assessment-quick: $(STAMP) ## the same with the per-item detection probability instead of the RFID model (seconds)
	@$(RUN) python bench/assessment/store_zones.py --model probability --out out/bench/assessment_probability
