"""Convert the Slocum glider logs of smerckel/gliderflight into the shipped heading log.

Not part of the package: it needs ``dbdreader`` (GPL-3, decodes Slocum .dbd files), which the
package does not depend on. Run once, in a scratch environment::

    python3 -m venv /tmp/dbd && /tmp/dbd/bin/pip install dbdreader numpy
    git clone https://github.com/smerckel/gliderflight /tmp/gliderflight   # commit 0ad087b
    /tmp/dbd/bin/python scripts/glider_log.py /tmp/gliderflight/data/dbd \\
        python/ufss/data/logs/glider_comet.csv

Every ``.dbd`` cycle of ``comet-2016-174-05-*.dbd`` becomes one row at ``m_present_time``
(Unix seconds). Each channel is written only where the glider logged it at that cycle (a dbd
file records a value when it changed or was sampled): no interpolation, no fill, an empty cell
where there was no sample. ``c_fin`` and ``c_heading`` are commands: held until the next value
(zero-order hold), as every ufss log is read. Angles stay in radians, depth in metres, as the
glider logs them; ``python/ufss/data/logformats/glider_comet.toml`` maps them with units.
"""

from __future__ import annotations

import argparse
import glob
import os

import numpy as np

#: Channels written, as the glider names them (angles rad, depth m, battery position inch).
CHANNELS = ("m_heading", "c_heading", "m_fin", "c_fin", "m_pitch", "m_roll", "m_depth",
            "m_battpos", "x_hd_fin_ap_ran")
#: Significant digits per channel (the glider's own resolution is coarser).
DIGITS = {"m_depth": 4, "m_battpos": 4, "x_hd_fin_ap_ran": 1}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dbd_dir", help="gliderflight's data/dbd (with the .cac caches)")
    ap.add_argument("out", help="CSV to write")
    args = ap.parse_args()
    import dbdreader  # GPL-3: only here, never in the package

    files = sorted(glob.glob(os.path.join(args.dbd_dir, "comet-2016-174-05-*.dbd")))
    d = dbdreader.MultiDBD(filenames=files, cacheDir=args.dbd_dir)
    t, _ = d.get("m_present_time")
    cols: dict[str, np.ndarray] = {}
    for name in CHANNELS:
        ts, v = d.get(name)
        col = np.full(len(t), np.nan)
        idx = np.searchsorted(t, ts)
        ok = (idx < len(t)) & (t[np.minimum(idx, len(t) - 1)] == ts)
        col[idx[ok]] = v[ok]
        if name.startswith("c_"):  # a command: unchanged until the next one (zero-order hold)
            last = np.maximum.accumulate(np.where(np.isnan(col), -1, np.arange(len(t))))
            col = np.where(last >= 0, col[np.maximum(last, 0)], np.nan)
        cols[name] = col
    with open(args.out, "w") as f:
        f.write("time_s," + ",".join(CHANNELS) + "\n")
        for i in range(len(t)):
            cells = [f"{t[i]:.3f}"]
            for name in CHANNELS:
                v = cols[name][i]
                cells.append("" if np.isnan(v) else f"{v:.{DIGITS.get(name, 5)}g}")
            f.write(",".join(cells) + "\n")
    print(f"wrote {args.out}: {len(t)} rows from {len(files)} files "
          f"({', '.join(os.path.basename(x) for x in files[:1])} ... {os.path.basename(files[-1])})")


if __name__ == "__main__":
    main()
