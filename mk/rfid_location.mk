# rfid_location: offline location benchmark on the simulated library_full world.
LOCATION_DATA := out/bench/location/data
LOCATION_BAGS := $(LOCATION_DATA)/library_full_inventory.bag $(LOCATION_DATA)/library_full_training.bag

.PHONY: bench-location bench-location-bags

$(LOCATION_BAGS):
	@$(RUN) python bench/location/make_library_full_bags.py --out $(LOCATION_DATA)

bench-location-bags: $(STAMP) ## record the simulated library_full bags for rfid_location (a few minutes)
	@$(RUN) python bench/location/make_library_full_bags.py --out $(LOCATION_DATA)

bench-location: $(STAMP) $(LOCATION_BAGS) ## rfid_location bench: clustering and Bayesian location on library_full
	@$(RUN) python bench/location/bench_location.py --data $(LOCATION_DATA) --out out/bench/location.json
