"""Reads a gi snapshot with h5py and with swiftsimio and prints what each saw, in SI, as JSON.

Used by analysis/tests/python_compat.rs; the Rust test compares the numbers with the ones it
wrote.
"""
import json
import sys

import h5py
import numpy as np
import swiftsimio


def with_h5py(path):
    with h5py.File(path, "r") as f:
        part = f["PartType0"]
        return {
            "n": int(f["Header"].attrs["NumPart_ThisFile"][0]),
            "time": float(f["Header"].attrs["Time"][0]),
            "code": f["Header"].attrs["Code"].decode(),
            "mass_sum": float(np.sum(part["Masses"][:])),
            "coord0": [float(x) for x in part["Coordinates"][0]],
            "u_max": float(np.max(part["InternalEnergies"][:])),
            "ids_sum": int(np.sum(part["ParticleIDs"][:].astype(np.int64))),
            "materials": sorted(f["Materials"].keys()),
            "granite_rho0": float(f["Materials/granite"].attrs["rho0_kg_m3"][0]),
            "unit_si_density": part["Densities"].attrs["Unit (SI)"].decode(),
        }


def with_swiftsimio(path):
    data = swiftsimio.load(path)
    gas = data.gas
    masses = gas.masses.to("kg").value
    coords = gas.coordinates.to("m").value
    return {
        "n": int(len(masses)),
        "time": float(data.metadata.time.to("s").value),
        "mass_sum": float(np.sum(masses)),
        "coord0": [float(x) for x in coords[0]],
        "rho_max": float(np.max(gas.densities.to("kg/m**3").value)),
        "p_max": float(np.max(gas.pressures.to("Pa").value)),
        "u_max": float(np.max(gas.internal_energies.to("J/kg").value)),
        "material_ids_sum": int(np.sum(gas.material_ids.value.astype(np.int64))),
    }


if __name__ == "__main__":
    path = sys.argv[1]
    print(json.dumps({"h5py": with_h5py(path), "swiftsimio": with_swiftsimio(path)}))
