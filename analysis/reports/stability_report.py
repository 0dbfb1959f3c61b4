"""The terminal text of a `locosoil stability` result (a pure function of its JSON-ready dict)."""


def StabilityText(r: dict, n_modes: int = 8) -> str:
    """The modal table and the closed-loop figures of a TerrainStability result."""
    def states(md):
        return ", ".join(f"{n} {p:.2f}" for n, p in md["dominant_states"])

    lines = [f"stability on {r['terrain']}: station (plant + soil) linearized about standing, discrete, "
             f"h = {r['time_step'] * 1e3:g} ms (equilibrium residual {r['equilibrium_residual']:.1e} per step)",
             f"open loop (constant actuation), {n_modes} least stable of {len(r['open_loop_eigenvalues'])} modes:",
             f"  {'|z|':>9}{'f (Hz)':>10}{'zeta':>9}  dominant states (participation)"]
    for md in r["modes"][:n_modes]:
        z = complex(*md["eigenvalue"])
        lines.append(f"  {abs(z):>9.5f}{md['frequency_hz']:>10.3f}{md['damping_ratio']:>9.3f}  {states(md)}")
    lines.append("soil modes (fastest; the feet on the soil spring through knees and hips):")
    for md in r["soil_modes"]:
        z = complex(*md["eigenvalue"])
        lines.append(f"  {abs(z):>9.5f}{md['frequency_hz']:>10.1f}{md['damping_ratio']:>9.3f}  {states(md)}")
    rho, mpc, obs = r["closed_loop_spectral_radius"], r["mpc_loop_spectral_radius"], r["observer_eigenvalue"]
    lines.append(f"closed loop, each MPC on its model with its observer (T = {r['controller_period'] * 1e3:g} ms): "
                 f"spectral radius leg {rho['leg']:.4f}, arm {rho['arm']:.4f}")
    lines.append(f"  without the observers: leg {mpc['leg']:.4f}, arm {mpc['arm']:.4f}; observer modes "
                 f"leg {obs['leg']:.2f}, arm {obs['arm']:.2f}")
    lines.append(f"  controllable: leg {r['controllable']['leg']}, arm {r['controllable']['arm']}; observable: "
                 f"leg {r['observable']['leg']}, arm {r['observable']['arm']}")
    lines.append("  leg MPC (model soil: sand) on other grounds: " + ", ".join(
        f"{g} {v:.4f}" for g, v in r["leg_spectral_radius_on_ground"].items()))
    if "stiffness_sweep" in r:
        rows = r["stiffness_sweep"]["rows"]
        lines.append(f"model sweep, ground K 1e4-3.4e9 N/m: rho {min(x['spectral_radius'] for x in rows):.4f}-"
                     f"{max(x['spectral_radius'] for x in rows):.4f}; unstable below "
                     f"{r['stiffness_sweep']['unstable_below_K'] or 'none'}")
        rows = r["period_sweep"]["rows"]
        lines.append("model sweep, period (ms: leg rho / arm rho): " + ", ".join(
            f"{x['period'] * 1e3:g}: {x['leg_spectral_radius']:.3f}/{x['arm_spectral_radius']:.3f}" for x in rows)
            + f"; unstable from {r['period_sweep']['unstable_from_period'] or 'none'}")
    for key, label, unit in (("simulated_stiffness_sweep", "ground K", "N/m"), ("simulated_period_sweep", "period", "s")):
        if key in r:
            sw = r[key]
            lines.append(f"simulated closed loop vs {label} ({unit}; error decay per 20 ms, * = unstable): " + ", ".join(
                f"{x['value']:.3g}: {'-' if x['decay_per_tick'] is None else format(x['decay_per_tick'], '.3f')}"
                + ("" if x["stable"] else "*") for x in sw["rows"]))
            lines.append(f"  stable range {sw['stable_range']}; unstable at {sw['unstable_values'] or 'none'}")
    if "full_loop" in r:
        fl = r["full_loop"]
        lines.append(f"full closed loop, tick map linearized by finite differences of the simulator "
                     f"({fl['rows'][0]['states']} states, {fl['rows'][0]['neutral_modes']} neutral):")
        for x in fl["rows"]:
            flip = "-" if x["flip_eigenvalue"] is None else f"{x['flip_eigenvalue'][0]:.3f}"
            lines.append(f"  T = {x['period'] * 1e3:g} ms: spectral radius {x['spectral_radius']:.4f} "
                         f"({x['per_20ms']:.4f} per 20 ms), flip mode {flip}")
        lines.append(f"  unstable from {fl['unstable_from_period'] or 'none'} s")
    return "\n".join(lines)
