# Targets of rfid_reader (issue 10, thesis 4.2): the LLRP driver and its emulated reader.
.PHONY: test-rfid-reader test-rfid-reader-unit

test-rfid-reader-unit: $(STAMP) ## unit tests of rfid_reader: conversions, config, driver vs the LLRP emulator (no master)
	@$(RUN) python -m pytest src/rfid_reader -q -m "not integration"

test-rfid-reader: $(STAMP) ## unit + integration tests of rfid_reader (llrp_reader node and readers.launch vs the emulator)
	@$(RUN) python -m pytest src/rfid_reader -q
