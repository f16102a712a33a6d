# One singulation of one tag by one antenna port of one reader.
# Every read keeps its own stamp, even when a reader reports reads in batches.
time stamp            # when the reader singulated the tag, reader clock turned into ROS time [s]
string epc            # Electronic Product Code, upper-case hex, no separators (24 digits for SGTIN-96)
string reader         # name of the reader that made the read, e.g. "reader_1"
uint8 antenna         # antenna port on that reader, 1-based [port number]
string antenna_frame  # tf frame of that antenna, e.g. "antenna_1_1"
float32 rssi          # received signal strength of the backscatter [dBm]
float32 phase         # backscatter phase [rad], in [0, 2*pi)
uint32 frequency      # carrier frequency of the read [kHz], e.g. 865700
