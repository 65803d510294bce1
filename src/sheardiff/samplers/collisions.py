"""Collision statistics of the averaging window: collision time, collisional stress, pressure
and the energy balance (paper section III, docs/theory.md "Energy balance")."""
from __future__ import annotations

import math

import numpy as np

from ..analysis.stress import collisional_stress, energy_balance_residual, pressure
from .base import Output, Sampler

__all__ = ["Collisions"]


class Collisions(Sampler):
    """Counters referenced to the start of the window; needs the kinetic stress (``T_ij_mean``)."""

    outputs = (
        Output("tau_c", (), "1/gamma", "mean time between two collisions of a particle, N t / (2 n_coll)",
               summary="tau_c"),
        Output("collision_frequency", (), "gamma", "collisions per particle per unit time",
               summary="collision_frequency"),
        Output("n_collisions", (), "1", "collisions in the averaging window", summary="n_collisions"),
        Output("collisional_stress", ("i", "j"), "m (gamma a)^2 / a^3",
               "collisional stress P^c from the collision virial", summary="collisional_stress"),
        Output("pressure", (), "m (gamma a)^2 / a^3", "tr(n T_ij + P^c)/3", summary="pressure"),
        Output("energy_balance_residual", (), "1",
               "relative residual of shear production = drag + collisional dissipation",
               summary="energy_balance_residual"),
        Output("tc_fraction", (), "1",
               "fraction of the window's collisions made elastic by the TC model (tc_time)", summary="tc_fraction"),
        Output("tau_encounter", (), "1/gamma",
               "mean time between two encounters of a particle (collisions that are not repeats of a pair "
               "whose latest collisions were with each other), N t / (2 n_enc)", summary="tau_encounter"),
        Output("collisions_per_encounter", (), "1",
               "collisions per encounter in the window (1 = no pair collides twice in a row)",
               summary="collisions_per_encounter"),
    )

    def start(self, frame, ctx):
        self.t0, self.nc0 = frame.time, frame.n_collisions
        self.virial0, self.loss0 = np.array(frame.virial, dtype=float), float(frame.energy_loss)
        self.tc0 = int(frame.n_tc_elastic)
        self.ne0 = int(frame.n_encounters)

    def finish(self, frame, ctx, results):
        p = ctx.params
        duration = frame.time - self.t0
        d_nc = frame.n_collisions - self.nc0
        tau_c = p.N * duration / (2.0 * d_nc) if d_nc > 0 else math.inf
        freq = 2.0 * d_nc / (p.N * duration) if duration > 0 else 0.0
        P_c = collisional_stress(np.asarray(frame.virial) - self.virial0, p.volume, duration)
        loss_rate = (float(frame.energy_loss) - self.loss0) / (p.volume * duration)
        T_ij = results["T_ij_mean"]
        n = p.number_density
        d_tc = int(frame.n_tc_elastic) - self.tc0
        d_ne = int(frame.n_encounters) - self.ne0
        return {"tau_encounter": float(p.N * duration / (2.0 * d_ne)) if d_ne > 0 else math.inf,
                "collisions_per_encounter": float(d_nc / d_ne) if d_ne > 0 else math.nan,"tc_fraction": float(d_tc / d_nc) if d_nc > 0 else 0.0, "tau_c": float(tau_c), "collision_frequency": float(freq), "n_collisions": int(d_nc),
                "collisional_stress": P_c, "pressure": float(pressure(T_ij, P_c, n)),
                "energy_balance_residual": float(energy_balance_residual(T_ij, P_c, n, float(p.tau_p),
                                                                         p.shear_rate, loss_rate))}
