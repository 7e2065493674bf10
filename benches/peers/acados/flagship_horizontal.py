#!/usr/bin/env python3
"""acados SQP-RTI on the flagship horizontal NMPC (specs/ship_landing.yaml, problem
`horizontal`), replaying the recorded closed-loop inputs of benches/recordings/<scenario>/
horizontal.jsonl, so acados' timings can be set beside `cargo bench --bench horizontal`.

Not part of CI. Needs an acados installation (its Python template `acados_template`, casadi,
the `t_renderer` binary in <acados>/bin, and libacados/libhpipm/libblasfeo in <acados>/lib):
see README.md beside this file. Environment: ACADOS_SOURCE_DIR=<acados>, and
LD_LIBRARY_PATH=<acados>/lib.

The problem, written again here by hand from the spec (the spec is the reference):
  x = [x, y, vx, vy, phi, phi_dot, theta, theta_dot, psi, psi_dot,
       x_b, y_b, vx_b, vy_b, psi_b, psi_dot_b]                        (nx = 16)
  u = [phi_cmd, theta_cmd, psi_dot_cmd, T_b, psi_dot_cmd_b]            (nu = 5)
  p = [a_x, a_y, a_bx, a_by, v_ref_b, psi_ref_b] per stage            (np = 6)
  dt = 0.1, ERK4 with 2 substeps, Gauss-Newton nonlinear least squares.
Our cost has no factor 1/2 and no dt scaling (docs/spec-format.md, "Cost"): J = sum r'Wr, so
acados gets W = 2 diag(w) and cost_scaling = 1 at every stage, the same objective.
Constraints: input bounds; phi, theta in +-35 deg and psi_dot in +-150 deg/s at stages 1..N;
vx^2 + vy^2 <= 22^2 at stages 0..N-1 (con_h, one-sided: lh = -1e10, which acados masks; the
spec's path rows hold at 0..N-1); x0 fixed.
All hard (our solver's `relax_state_rows` fallback for infeasible QPs is not reproduced: an
infeasible QP shows as a nonzero acados status, counted and printed).

Initial guesses as our solver makes them: after a reset our cold guess (inputs at zero, states
simulated from x0 and projected into their bounds), otherwise the last solution shifted by one
stage (the last state integrated), both set between solves, outside acados' timers
(`--guess keep` leaves acados' own warm start: the last solution, unshifted).

Per recorded solve: (reset where `reset` is true), set the stage parameters, preparation
phase (rti_phase 1), set x0, feedback phase (rti_phase 2). Timed by acados' own timers:
time_tot of both phases (RTI), time_tot of the preparation, time_lin, time_qp, and the QP
iterations; the wall clock around the two solve calls (ctypes included) is printed too.
"""
import argparse
import json
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", "..", ".."))
SCENARIOS = ["link_loss", "moving_boat", "waves", "wind"]

STATES = ["x", "y", "vx", "vy", "phi", "phi_dot", "theta", "theta_dot", "psi", "psi_dot",
          "x_b", "y_b", "vx_b", "vy_b", "psi_b", "psi_dot_b"]
ONLINE = ["a_x", "a_y", "a_bx", "a_by", "v_ref_b", "psi_ref_b"]

# Parameters of specs/ship_landing.yaml.
g = 9.81
D = 0.1
D_b = 0.1
k_phi, omega_phi, xi_phi = 0.95, 9.0, 0.72
k_theta, omega_theta, xi_theta = 1.02, 11.0, 0.7
k_psi, tau_psi = 1.0, 0.1
k_b, tau_b = 1.0, 1.5
tilt_max = 35 * np.pi / 180
psi_dot_max = 150 * np.pi / 180
v_max = 22.0
T_b_min, T_b_max = -2.0, 2.5
psi_dot_b_max = 0.3
q_along, q_cross, q_vel, r_drone, r_boat, q_mission = 5.0, 1.0, 2.0, 5.0, 1.0, 0.5
terminal_factor = 10.0
DT = 0.1


def model():
    import casadi as ca
    from acados_template import AcadosModel

    s = {n: ca.SX.sym(n) for n in STATES}
    u_names = ["phi_cmd", "theta_cmd", "psi_dot_cmd", "T_b", "psi_dot_cmd_b"]
    c = {n: ca.SX.sym(n) for n in u_names}
    p = {n: ca.SX.sym(n) for n in ONLINE}
    x = ca.vertcat(*[s[n] for n in STATES])
    u = ca.vertcat(*[c[n] for n in u_names])
    pp = ca.vertcat(*[p[n] for n in ONLINE])
    phi, theta, psi, psi_b = s["phi"], s["theta"], s["psi"], s["psi_b"]
    f = {
        "x": s["vx"],
        "y": s["vy"],
        "vx": g * (ca.cos(psi) * ca.tan(theta) + ca.sin(psi) * ca.tan(phi) / ca.cos(theta))
        - D * s["vx"] + p["a_x"],
        "vy": g * (ca.sin(psi) * ca.tan(theta) - ca.cos(psi) * ca.tan(phi) / ca.cos(theta))
        - D * s["vy"] + p["a_y"],
        "phi": s["phi_dot"],
        "phi_dot": k_phi * omega_phi**2 * c["phi_cmd"] - 2 * xi_phi * omega_phi * s["phi_dot"]
        - omega_phi**2 * phi,
        "theta": s["theta_dot"],
        "theta_dot": k_theta * omega_theta**2 * c["theta_cmd"]
        - 2 * xi_theta * omega_theta * s["theta_dot"] - omega_theta**2 * theta,
        "psi": s["psi_dot"],
        "psi_dot": (k_psi * c["psi_dot_cmd"] - s["psi_dot"]) / tau_psi,
        "x_b": s["vx_b"],
        "y_b": s["vy_b"],
        "vx_b": ca.cos(psi_b) * c["T_b"] - D_b * s["vx_b"] + p["a_bx"],
        "vy_b": ca.sin(psi_b) * c["T_b"] - D_b * s["vy_b"] + p["a_by"],
        "psi_b": s["psi_dot_b"],
        "psi_dot_b": (k_b * c["psi_dot_cmd_b"] - s["psi_dot_b"]) / tau_b,
    }
    dx, dy = s["x"] - s["x_b"], s["y"] - s["y_b"]
    rel_pos = [ca.cos(psi_b) * dx + ca.sin(psi_b) * dy, -ca.sin(psi_b) * dx + ca.cos(psi_b) * dy]
    rel_vel = [s["vx"] - s["vx_b"], s["vy"] - s["vy_b"]]
    # Stage residuals; the mission reference v_ref_b (cos, sin)(psi_ref_b) is moved into the
    # residual (y_ref = 0), since it depends on the stage's online parameters.
    mission = [s["vx_b"] - p["v_ref_b"] * ca.cos(p["psi_ref_b"]),
               s["vy_b"] - p["v_ref_b"] * ca.sin(p["psi_ref_b"])]
    y = ca.vertcat(*rel_pos, *rel_vel, c["phi_cmd"], c["theta_cmd"], c["psi_dot_cmd"],
                   c["T_b"], c["psi_dot_cmd_b"], *mission)
    w = [q_along, q_cross, q_vel, q_vel, r_drone, r_drone, r_drone, r_boat, r_boat,
         q_mission, q_mission]
    y_e = ca.vertcat(*rel_pos, *rel_vel)
    w_e = [terminal_factor * v for v in (q_along, q_cross, q_vel, q_vel)]

    m = AcadosModel()
    m.name = "ship_horizontal"
    m.x, m.u, m.p = x, u, pp
    m.f_expl_expr = ca.vertcat(*[f[n] for n in STATES])
    m.cost_y_expr, m.cost_y_expr_e = y, y_e
    m.con_h_expr = s["vx"] ** 2 + s["vy"] ** 2
    m.con_h_expr_0 = s["vx"] ** 2 + s["vy"] ** 2
    return m, np.array(w), np.array(w_e)


def make_solver(N, qp_solver, warm, cond_n, build_dir, hpipm_mode):
    from acados_template import AcadosOcp, AcadosOcpSolver
    import acados_template.utils as au

    # acados asks for t_renderer >= 0.2.1 and downloads it otherwise; the tera_renderer
    # snapshot here is 0.2.0 (built from source, README.md): accept the version it has.
    want = os.environ.get("ACADOS_TERA_VERSION")
    if want:
        au.TERA_DEFAULT_VERSION = want

    m, w, w_e = model()
    ocp = AcadosOcp()
    ocp.model = m
    ocp.solver_options.N_horizon = N
    ocp.solver_options.tf = N * DT
    ocp.parameter_values = np.zeros(len(ONLINE))
    ocp.cost.cost_type_0 = "NONLINEAR_LS"
    ocp.cost.cost_type = "NONLINEAR_LS"
    ocp.cost.cost_type_e = "NONLINEAR_LS"
    # J = sum r'Wr (ours) = sum 1/2 r'(2W)r (acados).
    ocp.cost.W_0 = np.diag(2 * w)
    ocp.cost.W = np.diag(2 * w)
    ocp.cost.W_e = np.diag(2 * w_e)
    ocp.cost.yref_0 = np.zeros(len(w))
    ocp.cost.yref = np.zeros(len(w))
    ocp.cost.yref_e = np.zeros(len(w_e))
    ocp.model.cost_y_expr_0 = m.cost_y_expr
    ocp.solver_options.cost_scaling = np.ones(N + 1)
    # Inputs.
    ocp.constraints.idxbu = np.arange(5)
    ocp.constraints.lbu = np.array([-tilt_max, -tilt_max, -psi_dot_max, T_b_min, -psi_dot_b_max])
    ocp.constraints.ubu = np.array([tilt_max, tilt_max, psi_dot_max, T_b_max, psi_dot_b_max])
    # Initial state (overwritten every solve).
    ocp.constraints.x0 = np.zeros(len(STATES))
    # States phi, theta, psi_dot at stages 1..N.
    idx = np.array([STATES.index(n) for n in ("phi", "theta", "psi_dot")])
    lim = np.array([tilt_max, tilt_max, psi_dot_max])
    ocp.constraints.idxbx = idx
    ocp.constraints.lbx, ocp.constraints.ubx = -lim, lim
    ocp.constraints.idxbx_e = idx
    ocp.constraints.lbx_e, ocp.constraints.ubx_e = -lim, lim
    # Horizontal speed at stages 0..N-1.
    # One-sided: a lower bound <= -ACADOS_INFTY (1e10) is masked out of the QP (a finite one such
    # as -1e9 is kept, and held HPIPM at its iteration cap; 0 would linearise into a cut).
    ocp.constraints.lh = np.array([-1e10])
    ocp.constraints.uh = np.array([v_max**2])
    ocp.constraints.lh_0 = np.array([-1e10])
    ocp.constraints.uh_0 = np.array([v_max**2])

    o = ocp.solver_options
    o.integrator_type = "ERK"
    o.sim_method_num_stages = 4
    o.sim_method_num_steps = 2
    o.hessian_approx = "GAUSS_NEWTON"
    o.nlp_solver_type = "SQP_RTI"
    o.qp_solver = qp_solver
    if qp_solver.startswith("PARTIAL") and cond_n:
        o.qp_solver_cond_N = cond_n
    o.qp_solver_iter_max = 100
    o.qp_solver_warm_start = warm
    o.hpipm_mode = hpipm_mode
    o.print_level = 0

    os.makedirs(build_dir, exist_ok=True)
    ocp.code_export_directory = os.path.join(build_dir, "c_generated_code")
    json_file = os.path.join(build_dir, "ocp.json")
    cwd = os.getcwd()
    os.chdir(build_dir)  # acados builds the generated code relative to the working folder
    try:
        solver = AcadosOcpSolver(ocp, json_file=json_file, verbose=False)
    finally:
        os.chdir(cwd)
    # The integrator of the spec (RK4, 2 substeps) in casadi, for the cold guess and the shift.
    import casadi as ca
    f = ca.Function("f", [m.x, m.u, m.p], [m.f_expl_expr])
    x, u, p = m.x, m.u, m.p
    h = DT / 2
    xn = x
    for _ in range(2):
        k1 = f(xn, u, p)
        k2 = f(xn + h / 2 * k1, u, p)
        k3 = f(xn + h / 2 * k2, u, p)
        k4 = f(xn + h * k3, u, p)
        xn = xn + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    step = ca.Function("step", [x, u, p], [xn])
    solver.step = lambda x, u, p: np.array(step(x, u, p)).ravel()
    return solver


def load(scenario):
    path = os.path.join(REPO, "benches", "recordings", scenario, "horizontal.jsonl")
    with open(path) as f:
        lines = [json.loads(l) for l in f if l.strip()]
    head, solves = lines[0], lines[1:]
    xi = [head["states"].index(n) for n in STATES]
    pi = [head["online"].index(n) for n in ONLINE]
    out = []
    for s in solves:
        x0 = np.array([s["x0"][i] for i in xi], dtype=float)
        stages = [np.array([np.nan if st[i] is None else st[i] for i in pi], dtype=float)
                  for st in s["online"]]
        out.append((bool(s["reset"]), bool(s.get("converge", False)), x0, stages))
    return out


BOUNDED = np.array([STATES.index(n) for n in ("phi", "theta", "psi_dot")])
BOUND = np.array([tilt_max, tilt_max, psi_dot_max])


def cold_guess(solver, N, x0, p):
    """Our solver's cold start (solvers/src/sqp.rs, cold_guess): inputs at zero (inside their
    bounds), states simulated from x0 and each projected into its bounds."""
    x = np.array(x0)
    u = np.zeros(5)
    solver.set(0, "x", x)
    for k in range(N):
        solver.set(k, "u", u)
        x = solver.step(x, u, p[k])
        x[BOUNDED] = np.clip(x[BOUNDED], -BOUND, BOUND)
        solver.set(k + 1, "x", x)


def shift(solver, N, p):
    """Our solver's shift (solvers/src/sqp.rs, shift): x_k <- x_{k+1}, u_k <- u_{k+1}, the
    last input kept and the last state integrated from it with the new stage N-1 parameters."""
    xs = [solver.get(k, "x") for k in range(N + 1)]
    us = [solver.get(k, "u") for k in range(N)]
    xs = xs[1:] + [None]
    us = us[1:] + [us[-1]]
    xs[N] = solver.step(xs[N - 1], us[N - 1], p[N - 1])
    for k in range(N):
        solver.set(k, "x", xs[k])
        solver.set(k, "u", us[k])
    solver.set(N, "x", xs[N])


def replay(solver, N, steps, warm="shift"):
    rows = []
    for reset, converge, x0, stages in steps:
        p = [stages[min(k, len(stages) - 1)] for k in range(N + 1)]
        if reset:
            solver.reset()
            cold_guess(solver, N, x0, p)
        elif warm == "shift":
            shift(solver, N, p)
        for k in range(N + 1):
            solver.set(k, "p", p[k])
        n_rti = 50 if converge else 1  # no recording has converge steps; kept for completeness
        tot = prep = lin = qp = wall = 0.0
        qp_it = 0
        status = 0
        for _ in range(n_rti):
            solver.options_set("rti_phase", 1)
            t = time.perf_counter()
            solver.solve()
            wall += time.perf_counter() - t
            tp = solver.get_stats("time_tot")
            prep += tp
            lin += solver.get_stats("time_lin")
            solver.set(0, "lbx", x0)
            solver.set(0, "ubx", x0)
            solver.options_set("rti_phase", 2)
            t = time.perf_counter()
            status = solver.solve()
            wall += time.perf_counter() - t
            tot += tp + solver.get_stats("time_tot")
            qp += solver.get_stats("time_qp")
            qp_it += int(np.sum(solver.get_stats("qp_iter")))
            # The QP's own status (2: iteration cap, 3: minimum step) is in the statistics,
            # not in what the RTI's solve returns.
            stats = solver.get_stats("statistics")
            qp_status = int(stats[1][-1]) if stats.shape[0] > 1 else 0
            status = status or qp_status
        rows.append((tot * 1e6, prep * 1e6, lin * 1e6, qp * 1e6, wall * 1e6, qp_it, status,
                     solver.get(0, "u")))
    return rows


def q(v):
    v = np.sort(np.asarray(v, dtype=float))
    if len(v) == 0:
        return (np.nan,) * 3
    return np.median(v), v[min(len(v) - 1, int(np.ceil(0.99 * len(v))) - 1)], v[-1]


def line(what, rows):
    tm, tp, tx = q([r[0] for r in rows])
    pm, _, _ = q([r[1] for r in rows])
    lm, _, _ = q([r[2] for r in rows])
    qm, qpp, qx = q([r[3] for r in rows])
    wm, wp, wx = q([r[4] for r in rows])
    im, ip, ix = q([r[5] for r in rows])
    bad = sum(1 for r in rows if r[6] != 0)
    print(f"acados horizontal replay {what}: {len(rows)} steps; RTI median {tm:.0f} µs p99 {tp:.0f} "
          f"max {tx:.0f} (wall clock median {wm:.0f} p99 {wp:.0f} max {wx:.0f}); preparation "
          f"median {pm:.0f} (time_lin {lm:.0f}); time_qp median {qm:.0f} p99 {qpp:.0f} max {qx:.0f}; "
          f"QP iterations median {im:.0f} p99 {ip:.0f} max {ix:.0f}; nonzero acados/QP status {bad}",
          flush=True)
    return dict(steps=len(rows), rti=(tm, tp, tx), prep=pm, lin=lm, qp=(qm, qpp, qx),
                wall=(wm, wp, wx), qp_iter=(im, ip, ix), nonzero_status=bad)


def main():
    a = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    a.add_argument("--horizons", default="40", help="comma-separated N (default 40)")
    a.add_argument("--qp", default="PARTIAL_CONDENSING_HPIPM",
                   help="comma-separated acados qp_solver values")
    a.add_argument("--warm", type=int, default=1, help="qp_solver_warm_start (0..3, default 1)")
    a.add_argument("--cond-n", type=int, default=0,
                   help="qp_solver_cond_N for partial condensing (default: acados' default, N)")
    a.add_argument("--hpipm-mode", default="BALANCE",
                   help="hpipm_mode: BALANCE (acados' default), SPEED_ABS, SPEED, ROBUST")
    a.add_argument("--build-dir", default=os.environ.get("ACADOS_BENCH_BUILD", "/tmp/acados/gen"),
                   help="where the generated C code and solver are built (not the repository)")
    a.add_argument("--passes", type=int, default=1,
                   help="replays of all scenarios; the last is reported (default 1)")
    a.add_argument("--guess", default="shift", choices=["shift", "keep"],
                   help="between solves: shift the last solution by one stage as our solver"
                   " does (default), or keep it as acados does by itself")
    a.add_argument("--json", help="write the summary lines to this JSON file")
    a.add_argument("--dump-u0", help="write every step's QP iterations and u0 to FILE.<N>.<qp>"
                   " (to compare the plans with our solver's)")
    args = a.parse_args()

    recordings = [(s, load(s)) for s in SCENARIOS]
    summary = []
    for qp_solver in args.qp.split(","):
        for N in [int(n) for n in args.horizons.split(",")]:
            d = os.path.join(args.build_dir, f"N{N}_{qp_solver}_w{args.warm}_{args.hpipm_mode}"
                             f"_c{args.cond_n}")
            solver = make_solver(N, qp_solver, args.warm, args.cond_n, d, args.hpipm_mode)
            tag = f"N={N} {qp_solver} warm={args.warm} {args.hpipm_mode} {args.guess}"
            if qp_solver.startswith("PARTIAL"):
                tag += f" cond_N={args.cond_n or N}"
            replay(solver, N, recordings[0][1], args.guess)  # a first pass, as our bench does
            for _ in range(args.passes):
                every = []
                per = []
                for scenario, steps in recordings:
                    rows = replay(solver, N, steps, args.guess)
                    per.append((scenario, rows))
                    every.extend(rows)
            if args.dump_u0:
                with open(f"{args.dump_u0}.{N}.{qp_solver}", "w") as f:
                    for scenario, rows in per:
                        for i, r in enumerate(rows):
                            u = " ".join(f"{v:.9e}" for v in r[7])
                            f.write(f"{scenario} {i} {r[5]} {u}\n")
            for scenario, rows in per:
                summary.append(dict(what=f"{tag} {scenario}", **line(f"{tag} {scenario}", rows)))
            summary.append(dict(what=f"{tag} all", **line(f"{tag} all", every)))
            del solver
    if args.json:
        with open(args.json, "w") as f:
            json.dump(summary, f, indent=1)


if __name__ == "__main__":
    sys.exit(main())
