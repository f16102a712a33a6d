"""Shared fixtures: a small two-zone data set with known answers."""
import pytest

from inventory_assessment.epc import sgtin96_hex

# Two product types per zone: jeans (zone A) and dresses (zone B)
JEANS = ("8412345", "012345")   # company prefix, indicator + item reference (13 digits together)
SHIRTS = ("8412345", "012346")
DRESSES = ("8412345", "054321")


def epc(kind, serial):
    return sgtin96_hex(*kind, serial)


@pytest.fixture
def dataset(tmp_path):
    """Files of a tiny assessment. Zone A: 4 jeans + 2 shirts exist (perpetual says 5 jeans, 2 shirts);
    the robot reads jeans 1-4, shirts 1-2 and dress 1 (a neighbouring item); the handheld reads
    jeans 1-3 and shirt 1. Zone B: 2 dresses, read by the robot only."""
    from inventory_assessment.epc import decode_epc

    j = [epc(JEANS, i) for i in range(1, 6)]
    s = [epc(SHIRTS, i) for i in range(1, 3)]
    d = [epc(DRESSES, i) for i in range(1, 3)]
    gtin = {k: decode_epc(epc(k, 1)).sku for k in (JEANS, SHIRTS, DRESSES)}
    files = {}

    def write(name, text):
        p = tmp_path / name
        p.write_text(text)
        files[name] = str(p)
        return str(p)

    write("robot_A.csv", "epc,timestamp\n" + "".join(f"{e},{10 + k}\n" for k, e in enumerate(j[:4] + s + d[:1])))
    write("robot_B.csv", "epc\n" + "".join(f"{e}\n" for e in d))
    write("hand_A.csv", "EPC\n" + "".join(f"{e}\n" for e in [*j[:3], s[0]]))
    write("zones.csv", f"zone,sku\nA,{gtin[JEANS]}\nA,{gtin[SHIRTS]}\nB,{gtin[DRESSES]}\n")
    write("perpetual.csv", f"sku,quantity\n{gtin[JEANS]},5\n{gtin[SHIRTS]},2\n{gtin[DRESSES]},2\n")
    write("layout.csv", "zone,area_m2,aisle_length_m\nA,20,6\nA,,4\nB,10,5\n")
    write("rounds.csv", "device,round,zone,duration_s,distance_m\nrobot,robot_A,A,100,20\nhandheld,hand_A,A,200,10\n"
          "robot,robot_B,B,50,8\n")
    # j[4] is alleged missing; the search did not find it
    write("verification.csv", f"zone,sku,found,readable,epc\nA,{gtin[JEANS]},no,no,\n")
    return {"files": files, "jeans": j, "shirts": s, "dresses": d, "gtin": gtin, "tmp": tmp_path}
