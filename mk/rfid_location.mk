# rfid_location: offline location benchmark on the simulated library_full world.
LOCATION_DATA := out/bench/location/data
LOCATION_BAGS := $(LOCATION_DATA)/library_full_inventory.bag $(LOCATION_DATA)/library_full_training.bag
LOCATION_TWIST := $(LOCATION_DATA)/twist
# auto against the best combination found with the ground truth (issue 19): three seeds of each drive
LOCATION_SEEDS := 11 21
LOCATION_AUTO_BAGS := $(foreach s,$(LOCATION_SEEDS),$(LOCATION_DATA)/seed$(s)/library_full_inventory.bag \
	$(LOCATION_DATA)/twist_seed$(s)/library_full_inventory.bag) $(LOCATION_TWIST)/library_full_inventory.bag

.PHONY: bench-location bench-location-bags bench-location-twist bench-location-twist-bags bench-location-auto

$(LOCATION_BAGS):
	@$(RUN) python bench/location/make_library_full_bags.py --out $(LOCATION_DATA)

bench-location-bags: $(STAMP) ## record the simulated library_full bags for rfid_location (cruise, a few minutes)
	@$(RUN) python bench/location/make_library_full_bags.py --out $(LOCATION_DATA)

bench-location: $(STAMP) $(LOCATION_BAGS) ## rfid_location bench: clustering and Bayesian location on library_full, then auto vs the best with ground truth
	@$(RUN) python bench/location/bench_location.py --data $(LOCATION_DATA) --out out/bench/location.json
	@$(MAKE) --no-print-directory bench-location-auto

$(LOCATION_DATA)/seed%/library_full_inventory.bag:
	@$(RUN) python bench/location/make_library_full_bags.py --out $(LOCATION_DATA)/seed$* --seed $*

$(LOCATION_DATA)/twist_seed%/library_full_inventory.bag:
	@$(RUN) python bench/location/make_library_full_bags.py --out $(LOCATION_DATA)/twist_seed$* --seed $* \
		--drive twist --rounds inventory

# --quick: direct and baseline candidates only, Bayes on the 0.30 m grid (what results.md reports; the full space
# with dendrograms and three grids is many times slower on two shared cores: BENCH_AUTO_FLAGS= runs it)
BENCH_AUTO_FLAGS ?= --quick
bench-location-auto: $(STAMP) $(LOCATION_BAGS) $(LOCATION_AUTO_BAGS) ## auto vs the best combination with ground truth and the baselines, 3 seeds per drive, 24 references and one per block
	@$(RUN) python bench/location/bench_auto.py $(BENCH_AUTO_FLAGS) --tags 200 --out out/bench/location_auto.json \
		--data $(LOCATION_DATA) --data $(LOCATION_TWIST) \
		$(foreach s,$(LOCATION_SEEDS),--data $(LOCATION_DATA)/seed$(s) --data $(LOCATION_DATA)/twist_seed$(s))

$(LOCATION_TWIST)/library_full_inventory.bag:
	@$(RUN) python bench/location/make_library_full_bags.py --out $(LOCATION_TWIST) --drive twist --rounds inventory

bench-location-twist-bags: $(STAMP) ## record stop-and-twist library_full rounds (Algorithm 2; ~15 min per round)
	@$(RUN) python bench/location/make_library_full_bags.py --out $(LOCATION_TWIST) --drive twist

bench-location-twist: $(STAMP) $(LOCATION_TWIST)/library_full_inventory.bag ## rfid_location bench on the stop-and-twist round
	@$(RUN) python bench/location/bench_location.py --data $(LOCATION_TWIST) --train-round inventory \
		--out out/bench/location_twist.json
