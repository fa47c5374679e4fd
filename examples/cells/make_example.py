"""Write example_opencellid.csv: a made-up base-station list in OpenCellID's real CSV format.

The masts are invented (a jittered grid of masts with 1-3 sectors each around 48.1374 N, 11.5755 E,
plus masts outside a 1000 x 800 m area and some GSM cells); no real cell is in the file.
    python examples/cells/make_example.py
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

CENTER = (48.1374, 11.5755)
COLUMNS = "radio,mcc,net,area,cell,unit,lon,lat,range,samples,changeable,created,updated,averageSignal"
M_PER_DEG_LAT = 111_132.0


def main(seed: int = 7) -> None:
    rng = np.random.default_rng(seed)
    m_per_deg_lon = M_PER_DEG_LAT * math.cos(math.radians(CENTER[0]))
    rows, cell = [COLUMNS], 10_000
    for gx in np.arange(-700.0, 701.0, 175.0):
        for gy in np.arange(-560.0, 561.0, 160.0):
            east, north = gx + rng.uniform(-45, 45), gy + rng.uniform(-45, 45)
            radio = rng.choice(["LTE", "LTE", "NR", "UMTS"])
            for _ in range(int(rng.integers(1, 4))):  # sectors of one mast, placed a few m apart
                e, n = east + rng.normal(0, 4), north + rng.normal(0, 4)
                lat = CENTER[0] + n / M_PER_DEG_LAT
                lon = CENTER[1] + e / m_per_deg_lon
                cell += int(rng.integers(1, 50))
                rows.append(f"{radio},262,{int(rng.integers(1, 4))},{40000 + int(gx) // 100},{cell},0,"
                            f"{lon:.6f},{lat:.6f},{int(rng.integers(300, 2000))},"
                            f"{int(rng.integers(5, 400))},1,1600000000,1700000000,0")
    Path(__file__).with_name("example_opencellid.csv").write_text("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
