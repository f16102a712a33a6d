# Readers of the reference robot (thesis 4.2.1): three 4-port readers, 12 antennas antenna_<reader>_<port>.
# One llrp_reader node per entry (launch/readers.launch). `defaults` apply to every entry; an entry may set any
# parameter of the README table; `ports` is an alias of `antennas`.
defaults:
  session: 2
  region: etsi_302208
readers:
  - {name: reader_1, host: 192.0.2.11, ports: [1, 2, 3, 4]}
  - {name: reader_2, host: 192.0.2.12, ports: [1, 2, 3, 4]}
  - {name: reader_3, host: 192.0.2.13, ports: [1, 2, 3, 4]}
