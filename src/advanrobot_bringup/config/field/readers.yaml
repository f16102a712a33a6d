# RFID readers of the reference robot (thesis 4.2.1): three readers with four antenna ports each.
# One rfid_reader LLRP node per entry (launch/field/readers.launch); set the hosts of your readers.
readers:
  - {name: reader_1, host: 192.0.2.11, ports: [1, 2, 3, 4]}
  - {name: reader_2, host: 192.0.2.12, ports: [1, 2, 3, 4]}
  - {name: reader_3, host: 192.0.2.13, ports: [1, 2, 3, 4]}
