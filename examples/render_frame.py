#!/usr/bin/env python3
"""Renders one fdem frame (triangles VTU and, if present, its joints VTU) to a PNG.

    python3 examples/render_frame.py out/brazilian_disc/frames/brazilian-disc_000010.vtu out.png [magnify]

Triangles are drawn at x_ref + magnify * displacement (default 1), coloured by sigma1 (MPa);
broken joints are red lines. Needs numpy and matplotlib; reads fdem's binary (base64) VTU.
"""
import base64, re, sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.collections import PolyCollection, LineCollection

TYPES = {"Float64": np.float64, "Int32": np.int32, "UInt64": np.uint64, "UInt8": np.uint8}

def arrays(path):
    text = open(path).read()
    out = {}
    for m in re.finditer(r'<DataArray type="(\w+)" Name="(\w+)"(?: NumberOfComponents="(\d+)")?[^>]*>([^<]*)</DataArray>', text):
        ty, name, nc, data = m.group(1), m.group(2), int(m.group(3) or 1), m.group(4).strip()
        raw = base64.b64decode(data)[8:]  # UInt64 header: byte count
        a = np.frombuffer(raw, dtype=TYPES[ty])
        out[name] = a.reshape(-1, nc) if nc > 1 else a
    return out

def main():
    tri_path, png = sys.argv[1], sys.argv[2]
    k = float(sys.argv[3]) if len(sys.argv) > 3 else 1.0
    a = arrays(tri_path)
    x = a["Points"][:, :2]
    if "displacement" in a:
        u = a["displacement"][:, :2]
        x = x - u + k * u
    conn = a["connectivity"].astype(np.int64).reshape(-1, 3)
    fig, ax = plt.subplots(figsize=(5, 5), dpi=120)
    s1 = a.get("sigma1", np.zeros(len(conn))) / 1e6
    pc = PolyCollection(x[conn], array=np.clip(s1, None, np.percentile(s1, 98)), cmap="viridis",
                        edgecolors="face", linewidths=0.2)
    ax.add_collection(pc)
    fig.colorbar(pc, ax=ax, shrink=0.7, label="sigma1 (MPa, compression +)")
    jpath = tri_path.replace("_0", "_joints_0", 1)
    try:
        j = arrays(jpath)
        broken = j["broken"] > 0
        # joint line cells sit on the pair mid-points; draw them on the magnified triangles by
        # nearest triangle node (the joints VTU has no displacement field)
        jp = j["Points"][:, :2]
        jc = j["connectivity"].astype(np.int64).reshape(-1, 2)[broken]
        xr = a["Points"][:, :2]
        segs = []
        for c in jc:
            seg = []
            for p in jp[c]:
                i = np.argmin(((xr - p) ** 2).sum(1))
                seg.append(x[i])
            segs.append(seg)
        ax.add_collection(LineCollection(segs, colors="red", linewidths=1.5))
        ax.set_title(f"{broken.sum()} of {len(broken)} joints broken (displacement x{k:g})")
    except FileNotFoundError:
        pass
    ax.autoscale()
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    fig.tight_layout()
    fig.savefig(png)

if __name__ == "__main__":
    main()
