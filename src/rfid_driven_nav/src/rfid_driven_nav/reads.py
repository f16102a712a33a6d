"""The domain form of one RFID read, independent of ROS messages (conversions.py builds it)."""
from typing import NamedTuple


class Read(NamedTuple):
    """One singulation: `stamp` [s] (0 = unstamped), `rssi` [dBm], `antenna` port (1-based)."""

    epc: str
    stamp: float
    reader: str = ""
    antenna: int = 0
    antenna_frame: str = ""
    rssi: float = float("nan")

    @property
    def antenna_name(self):
        """The antenna as the store records it: its tf frame, or "reader:port" when the frame is unset."""
        return self.antenna_frame or f"{self.reader}:{self.antenna}"
