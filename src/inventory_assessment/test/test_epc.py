"""EPC decoding through epcpy: GS1 TDS examples, other schemes and non-GS1 codes."""
import pytest

from inventory_assessment.epc import KIND_EPC_SCHEME, KIND_GTIN, KIND_NOT_GS1, decode_epc, normalise_sku, sgtin96_hex


def test_gs1_tds_sgtin96_example_decodes_to_its_gtin():
    d = decode_epc("3074257BF7194E4000001A85")
    assert d.kind == KIND_GTIN and d.scheme == "sgtin"
    assert d.uri == "urn:epc:id:sgtin:0614141.812345.6789"
    assert d.sku == "80614141123458"  # indicator 8 + 0614141 + 12345 + check digit 8


def test_sgtin96_encoding_round_trips_the_tds_example():
    assert sgtin96_hex("0614141", "812345", 6789, filter_value=3) == "3074257BF7194E4000001A85"


def test_lower_case_and_separators_are_accepted():
    assert decode_epc("3074-257b-f719-4e40-0000-1a85").sku == "80614141123458"


def test_other_gs1_scheme_is_counted_under_its_identity():
    d = decode_epc("3474257BF7194E4000001A85")  # GIAI-96
    assert d.kind == KIND_EPC_SCHEME and d.scheme == "giai"
    assert d.sku == d.uri and d.uri.startswith("urn:epc:id:giai:")
    assert "own identity" in d.note


@pytest.mark.parametrize("code", ["E2801160600002054CC2096F", "0000000000000000", "ABCD"])
def test_non_gs1_epc_is_kept_under_its_own_code(code):
    d = decode_epc(code)
    assert d.kind == KIND_NOT_GS1 and not d.gs1
    assert d.sku == code.upper()
    assert "own code" in d.note


def test_non_hex_is_refused():
    with pytest.raises(ValueError, match="not a hexadecimal EPC"):
        decode_epc("not-an-epc!")


def test_sku_normalisation_matches_decoded_gtins():
    assert normalise_sku("80614141123458") == "80614141123458"
    assert normalise_sku("8412345123450") == "08412345123450"  # GTIN-13 with a valid check digit
    assert normalise_sku("3074257BF7194E4000001A85") == "80614141123458"  # an EPC given as SKU
    assert normalise_sku(" REF-77 ") == "REF-77"  # a retailer code stays as is
