"""EPC decoding to product types (SKU) through epcpy (GS1 EPC Tag Data Standard).

§5.1.1: "An EPC encloses the item's corresponding SKU code, which makes the comparison of the two
different inventory types possible." The SKU of an SGTIN (the scheme of garments and books, §5.2.1) is
its GTIN-14. Every other EPC scheme epcpy decodes (SSCC, GRAI, GIAI, GID, ...) carries no product type
shared by several items, so such an EPC is its own SKU, written as its pure-identity URI. A code that is
not an EPC of the GS1 TDS at all (a TID, a proprietary or a blank code) is kept and counted under its own
hex code, and `DecodedEpc.note` says so; nothing read is ever dropped.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache

from epcpy import ConvertException, hex_to_tag_encodable
from epcpy.epc_schemes.sgtin import SGTIN, SGTINFilterValue

HEX_RE = re.compile(r"^[0-9A-F]+$")

#: Decoding outcome kinds.
KIND_GTIN = "gtin"          # an SGTIN: the SKU is its GTIN-14
KIND_EPC_SCHEME = "epc"     # another GS1 TDS scheme: the SKU is its pure identity URI
KIND_NOT_GS1 = "not-gs1"    # not a GS1 TDS EPC: kept under its own hex code


@dataclass(frozen=True)
class DecodedEpc:
    epc: str            # upper-case hex as read
    kind: str           # KIND_GTIN, KIND_EPC_SCHEME or KIND_NOT_GS1
    scheme: str         # "sgtin", "sscc", ... or "" when not GS1
    sku: str            # GTIN-14, pure identity URI, or the hex code itself
    uri: str            # pure identity URI, "" when not GS1
    note: str = ""      # why the EPC is counted under its own code

    @property
    def gs1(self):
        return self.kind != KIND_NOT_GS1


def normalise_epc(text):
    """Upper-case hex without separators or a 0x prefix; None when `text` is not hex."""
    t = str(text).strip().upper().replace(" ", "").replace("-", "").replace(":", "")
    if t.startswith("0X"):
        t = t[2:]
    return t if t and HEX_RE.match(t) else None


@lru_cache(maxsize=200_000)
def decode_epc(epc):
    """Decode one EPC (hex) to its SKU. Never raises for hex input; see the module docstring."""
    hex_epc = normalise_epc(epc)
    if hex_epc is None:
        raise ValueError(f"'{epc}' is not a hexadecimal EPC")
    if len(hex_epc) < 24:  # every GS1 TDS binary encoding has 96 bits or more
        return DecodedEpc(hex_epc, KIND_NOT_GS1, "", hex_epc, "",
                          f"{len(hex_epc) * 4} bits: shorter than any GS1 EPC; counted under its own code")
    try:
        tag = hex_to_tag_encodable(hex_epc)
    except (ConvertException, ValueError, KeyError, IndexError) as exc:
        return DecodedEpc(hex_epc, KIND_NOT_GS1, "", hex_epc, "",
                          f"not a GS1 EPC ({exc}); counted under its own code")
    scheme = type(tag).__name__.lower()
    if isinstance(tag, SGTIN):
        return DecodedEpc(hex_epc, KIND_GTIN, scheme, tag.gtin(), tag.epc_uri)
    return DecodedEpc(hex_epc, KIND_EPC_SCHEME, scheme, tag.epc_uri, tag.epc_uri,
                      f"{scheme.upper()} carries no product type; counted under its own identity")


def gtin_check_digit_ok(digits):
    """GS1 mod-10 check digit of a GTIN-8/12/13/14."""
    body, check = digits[:-1], int(digits[-1])
    total = sum(int(d) * (3 if i % 2 == 0 else 1) for i, d in enumerate(reversed(body)))
    return (10 - total % 10) % 10 == check


def normalise_sku(text):
    """A SKU as written in a perpetual inventory or zone file, made comparable with decoded EPCs.

    A GTIN-8, -12, -13 or -14 with a valid check digit becomes its GTIN-14 (zero-padded); an EPC pure
    identity URI stays as is; a hex EPC becomes the SKU it decodes to; anything else is kept verbatim
    (stripped), so a retailer's own codes still match among themselves.
    """
    t = str(text).strip()
    if t.isdigit() and len(t) in (8, 12, 13, 14) and gtin_check_digit_ok(t):
        return t.zfill(14)
    if t.lower().startswith("urn:epc:id:"):
        return t
    hex_epc = normalise_epc(t)
    if hex_epc is not None and len(hex_epc) == 24 and not t.isdigit():
        return decode_epc(hex_epc).sku
    return t


def sgtin96_hex(company_prefix, item_reference, serial, filter_value=1):
    """Encode an SGTIN-96 (used by tests and the synthetic data of the bench); `item_reference` includes
    the indicator digit, as in the URI urn:epc:id:sgtin:<company prefix>.<item reference>.<serial>."""
    tag = SGTIN(f"urn:epc:id:sgtin:{company_prefix}.{item_reference}.{serial}")
    return tag.hex(binary_coding_scheme=SGTIN.BinaryCodingScheme.SGTIN_96,
                   filter_value=SGTINFilterValue(str(filter_value))).upper()
