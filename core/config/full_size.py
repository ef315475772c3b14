"""The full-size vehicles a configuration describes, with the estimates they rest on.

:func:`full_size_vehicle` gives the truck's single-track vehicle: its axles from the axle
modules front to rear, the cornering stiffnesses the modules leave open from the static axle
loads, and a yaw inertia the truck leaves open estimated from its mass and length.
:func:`combination_from_configuration` gives, for a configuration with a trailer and a fifth
wheel, the tractor-semitrailer combination (:class:`~pibrick.core.models.articulated.Combination`).
Both return one sentence per estimate, naming its value and source (the analysis reports them).

Static loads of a combination (docs/physics.md section 6)
---------------------------------------------------------
The trailer rests on the kingpin and its axle group. The axle group is taken as one support at
its centroid ``e_bar = mean(e_j)`` with the load shared equally between its axles (a
load-equalising bogie); the kingpin carries
``F_k = m_2 g (e_bar - d) / e_bar`` (lever rule about the CoG). The tractor's axle loads then
include ``F_k`` at the hitch station: by superposition on the rigid frame with equal axle springs
(:func:`~pibrick.core.estimation.mass.static_axle_loads`) they are the loads of a body of weight
``m_1 g + F_k`` at the combined station ``(m_1 g s_cg + F_k s_h) / (m_1 g + F_k)``. Missing
cornering stiffnesses are ``c_alpha F_z`` with the truck's cornering coefficient (default
5.5 /rad, OpenPBS). The tractor's **mass and inertia** in the dynamic model stay its own; the
kingpin load changes only the axle loads (and so the estimated stiffnesses).
"""

from __future__ import annotations

import numpy as np
from pibrick.core.config.configuration import Configuration, ModuleKind
from pibrick.core.errors import InvalidParameter, with_prefix
from pibrick.core.estimation.mass import (
    estimate_yaw_inertia,
    static_axle_loads,
)
from pibrick.core.estimation.tyres import (
    TRUCK_TYRE,
    TyreType,
    axle_cornering_stiffness,
    cornering_stiffness_from_load,
    tyre_type,
)
from pibrick.core.models.articulated import Combination, Semitrailer
from pibrick.core.models.vehicle import Axle, G, Vehicle

__all__ = [
    "combination_from_configuration",
    "full_size_vehicle",
]


# ------------------------------------------------------------------------------------------------
# the truck's single-track vehicle
# ------------------------------------------------------------------------------------------------
def _axle_rows(config: Configuration) -> list[tuple[float, float, float | None, int]]:
    """(station, steer ratio, given stiffness, module index) per axle, front to rear."""
    rows = []
    index = {id(m): i for i, m in enumerate(config.modules)}
    for m in config.axle_modules():
        for s in m.axle_stations_m():
            rows.append((s, m.steer_ratio, m.cornering_stiffness_n_per_rad, index[id(m)]))
    rows.sort(key=lambda r: (r[0], r[3]))
    return rows


def truck_tyre(config: Configuration) -> TyreType:
    """The full-size tyre type of a configuration (the truck's ``tyre``; the default truck tyre
    for the relaxation length when it is ``"linear"``)."""
    t = config.truck.tyre
    return TRUCK_TYRE if t == "linear" else tyre_type(t, "truck.tyre")


def estimated_stiffness(config: Configuration, loads: np.ndarray, tyres: list[int]) -> tuple[np.ndarray, str]:
    """Estimated full-size axle stiffnesses from static loads with the truck's tyre law
    (docs/physics.md section 11.3) and the law's one-line description."""
    t = config.truck
    if t.tyre == "linear":
        return (cornering_stiffness_from_load(np.asarray(loads, dtype=float), t.cornering_coefficient_per_rad),
                f"C = c_alpha F_z with truck.cornering_coefficient_per_rad {t.cornering_coefficient_per_rad:g} /rad")
    ty = tyre_type(t.tyre, "truck.tyre")
    values = axle_cornering_stiffness(loads, ty, tyres)
    return values, f"C = n c1 sin(2 atan(F_z/(n c2))) of the {ty.name}"


def _axle_tyres(config: Configuration) -> list[int]:
    """Full-size tyres per axle, front to rear (in :func:`_axle_rows`' order)."""
    return [m.full_size_tyres_per_axle() for m in config.module_of_each_axle()]


def full_size_vehicle(config: Configuration) -> tuple[Vehicle, tuple[str, ...]]:
    """The full-size single-track vehicle of a configuration and the estimates it rests on.

    Axles come from the axle modules front to rear (a tandem gives two axles at its station
    -/+ ``tandem_spread_m / 2``), steer ratios from the modules. A module's cornering stiffness
    of None is estimated as ``C_i = truck.cornering_coefficient_per_rad * F_z,i`` with the
    static axle loads of :func:`~pibrick.core.estimation.mass.static_axle_loads` (rigid frame on equal
    axle springs for three or more axles; docs/physics.md section 11). A yaw inertia of None is
    estimated by :func:`~pibrick.core.estimation.mass.estimate_yaw_inertia` from the mass and
    ``truck.chassis_length_m`` taken as the overall length.

    Returns
    -------
    (Vehicle, tuple of str)
        The vehicle and one sentence per estimate, naming its value and source.
    """
    t = config.truck
    rows = _axle_rows(config)
    stations = [r[0] for r in rows]
    notes: list[str] = []
    stiff: list[float] = []
    if any(r[2] is None for r in rows):
        loads = static_axle_loads(t.mass_kg, t.cog_station_m, stations)
        if len(rows) > 2:
            notes.append(
                f"full-size static axle loads of the {len(rows)} axles from a rigid frame on equal axle springs "
                "(statically indeterminate)"
            )
    tyres = _axle_tyres(config)
    if any(r[2] is None for r in rows):
        est, law = estimated_stiffness(config, loads, tyres)
    for j, (s, _, c, i) in enumerate(rows):
        if c is None:
            value = float(est[j])
            notes.append(
                f"axle {j + 1} (modules[{i}], {config.modules[i].id}) cornering stiffness estimated: "
                f"{loads[j] / 1000.0:.2f} kN static load on {tyres[j]} tyres = {value / 1000.0:.1f} kN/rad "
                f"({value / float(loads[j]):.2f} /rad; {law})"
            )
        else:
            value = c
        stiff.append(value)
    if t.yaw_inertia_kgm2 is not None:
        inertia = t.yaw_inertia_kgm2
    else:
        wheelbase = stations[-1] - stations[0]
        length = max(t.chassis_length_m, wheelbase)
        inertia = estimate_yaw_inertia(t.mass_kg, wheelbase, length)
        notes.append(
            f"yaw inertia estimated: {inertia:,.0f} kg m^2 from mass {t.mass_kg:,.0f} kg and overall length "
            f"{length:.2f} m (truck.chassis_length_m; radius of gyration 0.3006 x length, calibrated on the OpenPBS "
            "6x2 tractor; about +-25 %)"
        )
    sigma = truck_tyre(config).relaxation_length_m
    axles = tuple(Axle(s, c, k, sigma) for (s, k, _, _), c in zip(rows, stiff))
    return Vehicle(t.name, t.mass_kg, inertia, t.cog_station_m, axles, t.roll), tuple(notes)


# ------------------------------------------------------------------------------------------------
# the tractor-semitrailer combination
# ------------------------------------------------------------------------------------------------
def combination_from_configuration(config: Configuration) -> tuple[Combination, tuple[str, ...]]:
    """The full-size combination of a configuration with a trailer and a fifth wheel.

    The tractor comes from :func:`pibrick.core.config.full_size.full_size_vehicle` (axles, steer ratios,
    mass, inertia or its estimate); axle stiffnesses the modules leave as None are re-estimated
    with the kingpin load included, and missing trailer stiffnesses from the trailer's static
    axle loads, both as ``c_alpha F_z`` with ``truck.cornering_coefficient_per_rad`` (default
    5.5 /rad, OpenPBS) — see the module docstring for the load split.

    Returns
    -------
    (Combination, tuple of str)
        The combination and one sentence per estimate.

    Raises
    ------
    InvalidParameter
        No trailer (field ``trailer``), no or several fifth_wheel modules (field ``modules``), a
        trailer CoG at or behind its axle group's centroid (field ``trailer.cog_offset_m``: the
        kingpin load would not be positive).
    """
    if not isinstance(config, Configuration):
        raise InvalidParameter("config must be a Configuration", "config")
    tr = config.trailer
    if tr is None:
        raise InvalidParameter("trailer: this configuration has no semitrailer", "trailer")
    fifth = [(i, m) for i, m in enumerate(config.modules) if m.kind == ModuleKind.FIFTH_WHEEL]
    if len(fifth) != 1:
        raise InvalidParameter(
            f"modules must hold exactly one fifth_wheel module for a semitrailer, got {len(fifth)}",
            "modules",
            1,
        )
    s_h = fifth[0][1].station_m
    t = config.truck
    e = np.asarray(tr.axle_offsets_m, dtype=float)
    e_bar = float(e.mean())
    d = tr.cog_offset_m
    if not d < e_bar:
        raise InvalidParameter(
            f"trailer.cog_offset_m {d:g} m must lie ahead of the trailer axles' centroid at {e_bar:g} m behind the "
            "hitch (else the kingpin carries no load)",
            "trailer.cog_offset_m",
            e_bar,
        )
    w2 = tr.mass_kg * G
    kingpin_n = w2 * (e_bar - d) / e_bar
    notes: list[str] = [
        (
            f"kingpin load {kingpin_n / 1000.0:.2f} kN = m_2 g (e_bar - d) / e_bar with the trailer axle "
            f"group as one support at its centroid {e_bar:.2f} m behind the hitch (lever rule)"
        )
    ]

    vehicle, vnotes = full_size_vehicle(config)
    notes += [n for n in vnotes if n.startswith("yaw inertia")]
    # per tractor axle: the module's given stiffness (None -> estimate), in full_size_vehicle's order
    rows = []
    for m in config.axle_modules():
        idx = config.module_index(m.id)
        for s in m.axle_stations_m():
            rows.append((s, idx, m.cornering_stiffness_n_per_rad))
    rows.sort(key=lambda r: (r[0], r[1]))
    given = [r[2] for r in rows]
    stiff = vehicle.cornering_stiffness.copy()
    if any(c is None for c in given):
        w1 = t.mass_kg * G
        s_comb = (w1 * t.cog_station_m + kingpin_n * s_h) / (w1 + kingpin_n)
        try:
            loads = static_axle_loads((w1 + kingpin_n) / G, s_comb, vehicle.stations_m)
        except InvalidParameter as err:
            i = fifth[0][0]
            raise InvalidParameter(
                f"modules[{i}].station_m: with the kingpin load of {kingpin_n / 1000.0:.1f} kN at the fifth "
                f"wheel ({s_h:g} m) the tractor axles cannot carry the load: {err.message}",
                f"modules[{i}].station_m",
                err.limit,
            ) from None
        est, law = estimated_stiffness(config, loads, _axle_tyres(config))
        for j, c in enumerate(given):
            if c is None:
                stiff[j] = float(est[j])
                notes.append(
                    f"tractor axle {j + 1} cornering stiffness estimated: {loads[j] / 1000.0:.2f} kN "
                    f"static load including the kingpin load = {stiff[j] / 1000.0:.1f} kN/rad ({law})"
                )
    tractor = Vehicle.from_arrays(
        vehicle.name,
        vehicle.mass_kg,
        vehicle.yaw_inertia_kgm2,
        vehicle.cog_station_m,
        vehicle.stations_m,
        stiff,
        vehicle.steer_ratios,
        vehicle.roll,
        [a.relaxation_length_m for a in vehicle.axles],
    )
    if tr.cornering_stiffness_n_per_rad is not None:
        c2 = tuple(tr.cornering_stiffness_n_per_rad)
    else:
        per_axle = (w2 - kingpin_n) / e.size
        est2, law2 = estimated_stiffness(config, np.full(e.size, per_axle), [2] * e.size)
        c2 = tuple(float(v) for v in est2)
        notes.append(
            f"trailer cornering stiffness estimated: {per_axle / 1000.0:.2f} kN per axle on single tyres "
            f"(axle group load shared equally) = {c2[0] / 1000.0:.1f} kN/rad per axle ({law2})"
        )
    try:
        trailer = Semitrailer(tr.name, tr.mass_kg, tr.yaw_inertia_kgm2, d, tr.axle_offsets_m, c2,
                              truck_tyre(config).relaxation_length_m)
    except InvalidParameter as err:  # pragma: no cover - the Trailer was validated already
        raise with_prefix(err, "trailer") from None
    return Combination(tractor, s_h, trailer), tuple(notes)


