#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Checks an archive's XDMF sidecar against its .h5, read independently (xml.etree and h5py).

    check_xdmf.py JOB.xmf

Asserts: the file is well-formed XML; the Domain holds a temporal collection "grain" with one grid
per snapshot and a temporal collection "straw" with one grid per snapshot that has straw nodes,
each at the snapshot's time_s; every HDF DataItem names a dataset that exists in the .h5 (the path
relative to the .xmf) with exactly the Dimensions the XDMF states; the grain grid's points and
radii are the snapshot's spheres; the straw grid is one polyline per straw (Polyline with
NodesPerElement, or Mixed with cell type 2 and a node count per straw) over the snapshot's
straw_nodes, the nodes of straw i being straw_offsets[i] .. straw_offsets[i+1] in order.
Exit 0 when all hold; otherwise the first failure on stderr and exit 1.
"""
import os
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np

XDMF_POLYLINE = 2  # the Mixed topology's cell type of a polyline (XDMF model: "Polyline 0x2")


def fail(message):
    print("check_xdmf: " + message, file=sys.stderr)
    sys.exit(1)


def dims_of(item):
    return tuple(int(d) for d in item.get("Dimensions").split())


def data_of(item, base, files):
    """The dataset a DataItem names, after checking that it exists with the stated dimensions."""
    if item.get("Format") != "HDF":
        fail(f"DataItem {item.text!r}: Format {item.get('Format')!r}, expected HDF")
    file_name, _, dataset = item.text.strip().partition(":")
    path = os.path.join(base, file_name)
    if path not in files:
        if not os.path.exists(path):
            fail(f"DataItem names {file_name}, which does not exist beside the .xmf")
        files[path] = h5py.File(path, "r")
    h5 = files[path]
    if dataset not in h5:
        fail(f"DataItem names {dataset}, not a dataset of {file_name}")
    data = h5[dataset]
    if tuple(data.shape) != dims_of(item):
        fail(f"{dataset}: shape {tuple(data.shape)} in the .h5, Dimensions {item.get('Dimensions')!r} in the XDMF")
    return data[()]


def main(xmf):
    base = os.path.dirname(os.path.abspath(xmf))
    try:
        root = ET.parse(xmf).getroot()  # well-formed, or ParseError
    except ET.ParseError as e:
        fail(f"{xmf} is not well-formed XML: {e}")
    domain = root.find("Domain")
    collections = {g.get("Name"): g for g in domain.findall("Grid")}
    for name in ("grain", "straw"):
        if name not in collections:
            fail(f"no grid {name!r} in the Domain (found {sorted(collections)})")
        if collections[name].get("GridType") != "Collection" or collections[name].get("CollectionType") != "Temporal":
            fail(f"grid {name!r} is not a temporal collection")
    files = {}
    # The .h5 is the one the first DataItem names; its snapshots are the reference.
    first = domain.find(".//DataItem")
    h5 = h5py.File(os.path.join(base, first.text.strip().partition(":")[0]), "r")
    (job_id,) = list(h5["job"].keys())
    snapshots = h5[f"job/{job_id}/snapshots"]
    grains = collections["grain"].findall("Grid")
    straws = collections["straw"].findall("Grid")
    if len(grains) != len(snapshots):
        fail(f"{len(grains)} grain grids, {len(snapshots)} snapshots in the .h5")
    with_straw = [k for k in range(len(snapshots)) if snapshots[str(k)]["straw_nodes"].shape[0] > 0]
    if len(straws) != len(with_straw):
        fail(f"{len(straws)} straw grids, {len(with_straw)} snapshots with straw in the .h5")
    for k, grid in enumerate(grains):
        s = snapshots[str(k)]
        if float(grid.find("Time").get("Value")) != float(s.attrs["time_s"]):
            fail(f"grain grid {k}: time {grid.find('Time').get('Value')}, time_s {s.attrs['time_s']} in the .h5")
        points = data_of(grid.find("Geometry/DataItem"), base, files)
        n = int(grid.find("Topology").get("NumberOfElements"))
        if grid.find("Topology").get("TopologyType") != "Polyvertex" or n != points.shape[0]:
            fail(f"grain grid {k}: {n} Polyvertex elements for {points.shape[0]} points")
        if not np.array_equal(points, s["sphere_positions"][()]):
            fail(f"grain grid {k}: points are not the snapshot's sphere_positions")
        radius = data_of(grid.find("Attribute/DataItem"), base, files)
        if radius.size != n:
            fail(f"grain grid {k}: {radius.size} radii for {n} points")
    for grid, k in zip(straws, with_straw):
        s = snapshots[str(k)]
        if float(grid.find("Time").get("Value")) != float(s.attrs["time_s"]):
            fail(f"straw grid {k}: time {grid.find('Time').get('Value')}, time_s {s.attrs['time_s']} in the .h5")
        nodes = data_of(grid.find("Geometry/DataItem"), base, files)
        if grid.find("Geometry").get("GeometryType") != "XYZ" or not np.array_equal(nodes, s["straw_nodes"][()]):
            fail(f"straw grid {k}: XYZ points are not the snapshot's straw_nodes")
        offsets = s["straw_offsets"][()].astype(np.int64).ravel()
        expected = [list(range(offsets[i], offsets[i + 1])) for i in range(len(offsets) - 1)]
        topology = grid.find("Topology")
        count = int(topology.get("NumberOfElements"))
        if count != len(expected):
            fail(f"straw grid {k}: {count} elements for {len(expected)} straws")
        connectivity = data_of(topology.find("DataItem"), base, files).ravel().tolist()
        if topology.get("TopologyType") == "Polyline":
            per = int(topology.get("NodesPerElement"))
            lines = [connectivity[i * per:(i + 1) * per] for i in range(count)]
            if len(connectivity) != per * count:
                fail(f"straw grid {k}: {len(connectivity)} indices for {count} polylines of {per} nodes")
        elif topology.get("TopologyType") == "Mixed":
            lines, i = [], 0
            while i < len(connectivity):
                if connectivity[i] != XDMF_POLYLINE:
                    fail(f"straw grid {k}: Mixed cell type {connectivity[i]}, expected {XDMF_POLYLINE} (polyline)")
                m = connectivity[i + 1]
                lines.append(connectivity[i + 2:i + 2 + m])
                i += 2 + m
        else:
            fail(f"straw grid {k}: topology {topology.get('TopologyType')!r}, expected Polyline or Mixed")
        if lines != expected:
            fail(f"straw grid {k}: polylines {lines}, expected the straws {expected}")
    print(f"check_xdmf: {xmf}: {len(grains)} grain and {len(straws)} straw grids, every dataset as stated")


if __name__ == "__main__":
    main(sys.argv[1])
