"""Shared request bodies of the server tests (imported by name: tests/server is on sys.path)."""

#: The api-v1.md example vehicle (2 axles).
FULL_2AXLE = {
    "name": "api example",
    "mass_kg": 18000,
    "yaw_inertia_kgm2": 130000,
    "cog_station_m": 2.6,
    "axles": [
        {"station_m": 0.0, "cornering_stiffness_n_per_rad": 400000, "steer_ratio": 1.0},
        {"station_m": 4.0, "cornering_stiffness_n_per_rad": 700000, "steer_ratio": 0.0},
    ],
}

#: A 3-axle rigid truck (6x2 with a tag axle), all values given.
FULL_3AXLE = {
    "name": "6x2",
    "mass_kg": 26000,
    "yaw_inertia_kgm2": 210000,
    "cog_station_m": 3.4,
    "axles": [
        {"station_m": 0.0, "cornering_stiffness_n_per_rad": 450000, "steer_ratio": 1.0},
        {"station_m": 4.2, "cornering_stiffness_n_per_rad": 600000, "steer_ratio": 0.0},
        {"station_m": 5.55, "cornering_stiffness_n_per_rad": 400000, "steer_ratio": 0.0},
    ],
}


def scaled_vehicle(vehicle: dict, k_l: float, mass_ratio: float, stiffness_ratio: float) -> dict:
    """A geometrically similar vehicle: lengths / k_l, mass * mass_ratio, I_z * mass_ratio / k_l^2,
    axle stiffnesses * stiffness_ratio."""
    import copy

    v = copy.deepcopy(vehicle)
    v["name"] = "scaled"
    v["mass_kg"] = vehicle["mass_kg"] * mass_ratio
    v["yaw_inertia_kgm2"] = vehicle["yaw_inertia_kgm2"] * mass_ratio / k_l**2
    v["cog_station_m"] = vehicle["cog_station_m"] / k_l
    for a in v["axles"]:
        a["station_m"] = a["station_m"] / k_l
        a["cornering_stiffness_n_per_rad"] = a["cornering_stiffness_n_per_rad"] * stiffness_ratio
    return v
