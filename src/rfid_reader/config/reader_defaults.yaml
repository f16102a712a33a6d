# Parameters of one llrp_reader (README table). Thesis 4.2.1: 4-port readers, ETSI band, dense-reader mode.
antennas: [1, 2, 3, 4]      # every port must be listed, or it will not report
tx_power_dbm: 0.0           # 0 = the reader's maximum [dBm]
session: 2                  # S2: fewer repeated reads per tag, more airtime for unread tags (RFID-PHYSICS.md)
mode_identifier: -1         # -1 = the reader's default; e.g. 1002 for Impinj AutoSet Dense Reader
tag_population: 32
region: etsi_302208
use_reader_frequency_table: true
impinj_phase: false         # true on Impinj readers to get phase (enables Impinj LLRP extensions)
trust_reader_clock: false
clock_smoothing: 0.01
keepalive_ms: 10000
