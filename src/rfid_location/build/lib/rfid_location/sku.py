"""Product type (SKU) of an EPC, for the pseudo-location mode of §6.2.4.

SGTIN-96 EPCs (header 0x30) are decoded with epcpy into company prefix and item reference, which together name
the product; any other EPC falls back to its first `prefix_digits` hex digits.
"""
from __future__ import annotations

from epcpy.epc_schemes.sgtin import SGTIN
from epcpy.utils.common import ConvertException


def sku_of(epc, prefix_digits=16):
    """'company.item_reference' for an SGTIN-96 EPC, else 'prefix:<first digits>'."""
    epc = epc.upper()
    if len(epc) == 24 and epc.startswith("30"):
        try:
            t = SGTIN.from_hex(epc)
            return f"{t._company_pref}.{t._item_ref}"
        except (ConvertException, ValueError):
            pass  # not a valid SGTIN-96 after all: fall back to the prefix
    return "prefix:" + epc[:prefix_digits]
