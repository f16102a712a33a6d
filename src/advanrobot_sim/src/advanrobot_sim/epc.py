"""SGTIN-96 EPCs for the simulated items (thesis §5.2.1, Fig. 5.6), encoded with epcpy.

A GTIN identifies the SKU (books: the ISBN-13 with its 978 prefix, §5.2.1); the serial number makes
each item unique. The EPC is the 96-bit SGTIN (GS1 Tag Data Standard): header 0x30, filter,
partition, company prefix, indicator + item reference, serial, written as 24 upper-case hex digits.
"""
from __future__ import annotations

from epcpy.epc_schemes.sgtin import SGTIN, SGTINFilterValue

#: GS1 filter values used here (TDS table 10-4): 1 = point-of-sale item.
FILTER_POS_ITEM = 1
MAX_SERIAL_SGTIN96 = 2**38 - 1


def gtin_check_digit(digits):
    """GS1 mod-10 check digit of a GTIN without its last digit (any length up to 13)."""
    total = sum(int(d) * (3 if i % 2 == 0 else 1) for i, d in enumerate(reversed(digits)))
    return str((10 - total % 10) % 10)


def gtin14(body13):
    """GTIN-14 from its first 13 digits (indicator + company prefix + item reference)."""
    if len(body13) != 13 or not body13.isdigit():
        raise ValueError(f"GTIN body must be 13 digits, got {body13!r}")
    return body13 + gtin_check_digit(body13)


def isbn13_gtin14(isbn12):
    """GTIN-14 of a book: indicator 0 + ISBN-13 (first 12 digits given, starting with 978)."""
    if len(isbn12) != 12 or not isbn12.startswith("978"):
        raise ValueError(f"expected the first 12 digits of an ISBN-13 starting with 978, got {isbn12!r}")
    return gtin14("0" + isbn12)


def sgtin96_hex(gtin, serial, company_prefix_length=7, filter_value=FILTER_POS_ITEM):
    """The SGTIN-96 EPC of item `serial` of SKU `gtin` (GTIN-14), as 24 upper-case hex digits."""
    if not 0 <= int(serial) <= MAX_SERIAL_SGTIN96:
        raise ValueError(f"SGTIN-96 serial must be in [0, 2^38), got {serial}")
    sgtin = SGTIN.from_gtin_plus_serial(gtin, str(int(serial)), company_prefix_length)
    return sgtin.hex(binary_coding_scheme=SGTIN.BinaryCodingScheme.SGTIN_96,
                     filter_value=SGTINFilterValue(str(filter_value))).upper()


def decode_sgtin96(epc_hex):
    """(GTIN-14, serial) of an SGTIN-96 EPC in hex; raises ValueError for anything else."""
    if len(epc_hex) != 24 or not epc_hex.upper().startswith("30"):
        raise ValueError(f"not an SGTIN-96 EPC (24 hex digits with header 30): {epc_hex!r}")
    try:
        sgtin = SGTIN.from_hex(epc_hex.upper())
    except Exception as e:  # epcpy raises its own ConvertException and ValueErrors
        raise ValueError(f"cannot decode SGTIN-96 {epc_hex!r}: {e}") from e
    return sgtin.gtin(), int(sgtin.epc_uri.rsplit(".", 1)[1])
