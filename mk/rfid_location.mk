# rfid_location: offline location benchmark on the simulated library_full world.
LOCATION_DATA := out/bench/location/data
LOCATION_BAGS := $(LOCATION_DATA)/library_full_inventory.bag $(LOCATION_DATA)/library_full_training.bag
LOCATION_TWIST := $(LOCATION_DATA)/twist

.PHONY: bench-location bench-location-bags bench-location-twist bench-location-twist-bags

$(LOCATION_BAGS):
	@$(RUN) python bench/location/make_library_full_bags.py --out $(LOCATION_DATA)

bench-location-bags: $(STAMP) ## record the simulated library_full bags for rfid_location (cruise, a few minutes)
	@$(RUN) python bench/location/make_library_full_bags.py --out $(LOCATION_DATA)

bench-location: $(STAMP) $(LOCATION_BAGS) ## rfid_location bench: clustering and Bayesian location on library_full
	@$(RUN) python bench/location/bench_location.py --data $(LOCATION_DATA) --out out/bench/location.json

$(LOCATION_TWIST)/library_full_inventory.bag:
	@$(RUN) python bench/location/make_library_full_bags.py --out $(LOCATION_TWIST) --drive twist --rounds inventory

bench-location-twist-bags: $(STAMP) ## record stop-and-twist library_full rounds (Algorithm 2; ~15 min per round)
	@$(RUN) python bench/location/make_library_full_bags.py --out $(LOCATION_TWIST) --drive twist

bench-location-twist: $(STAMP) $(LOCATION_TWIST)/library_full_inventory.bag ## rfid_location bench on the stop-and-twist round
	@$(RUN) python bench/location/bench_location.py --data $(LOCATION_TWIST) --train-round inventory \
		--out out/bench/location_twist.json
