#!/usr/bin/env python3
"""Cross-check sortie's NMPC solver (SQP, each QP by its active set or Clarabel) against CasADi + IPOPT.

Reads the problems sortie exported (JSON: a list, see
systems/src/planners/mpc/crosscheck.rs), builds the same nonlinear program for each:

  minimise  J = sum over UAVs of
              w_terminal |p_N - p_trans|^2 / L^2 + w_heading (theta_N - theta_trans)^2
            + (1/N) sum_k [ w_speed ((v_k - v_max)/v_max)^2 + w_turn (w_k/w_max)^2
                          + w_smooth (((v_k - v_{k-1})/dv)^2 + ((w_k - w_{k-1})/dw)^2) ]
  subject to the unicycle of paper 000 eq. (3), v_min <= v <= v_max, |w| <= w_max,
             |v_k - v_{k-1}| <= dv, |w_k - w_{k-1}| <= dw,
             |p - c_m| >= r_m + r_safe and |p_i - p_j| >= d_safe at every step and at the
             terminal extension points (flying on at v_{N-1}, the turn rate unwound to zero
             at the rate limit), and |p - c_m| >= r_m + r_safe at 8 points along the stopping
             line (each obstacle row as |p - c_m|^2 - h^2 >= (r_m + r_safe)^2, h half the
             longer chord to the sample's neighbours, so the chords keep clear too);
             for problems logged in flight also |p_i - q_j(k)| >= d_safe from the predicted
             positions q_j of the UAVs outside the group, and the world's rectangle on the
             horizon and the stopping point,

solves it with IPOPT from the same starting guess, and compares the optimum cost and the
largest constraint violation with sortie's. IPOPT gets the formulation its users write for
NMPC (multiple shooting, SX, `nlpsol` built once; see `build`) and only its solve calls are
timed (the call's wall time; `eval ms` is the part CasADi spent evaluating the functions and
derivatives, the rest is IPOPT's own work); its iteration count and return status are
printed beside the times. Exit status 1 if the costs differ by more than
--tolerance (relative, default 1 %) or either solution violates a constraint by more than
--feasibility (m); 2 for unusable input. A problem marked `must_converge: false` (logged in
flight, maybe infeasible) on which either side ends without a feasible optimum is reported
and not compared.

Usage: mpc_ipopt_check.py PROBLEMS.json [--repeats N] [--tolerance 0.01] [--ipopt KEY=VALUE ...]
"""

import argparse
import json
import math
import statistics
import sys
import time


def build(p, ca, ipopt_options=None):
    """The problem as CasADi + IPOPT users write an NMPC: multiple shooting (every state a
    variable, the unicycle as equality constraints, so the KKT system stays sparse and
    banded), SX expressions, the solver built once with `nlpsol`. Returns the solver, the
    starting point (sortie's projected guess and its rollout), the bounds, and how to read the
    controls back out of a solution."""
    n, dt, b, w = p["steps"], p["dt"], p["bounds"], p["weights"]
    reach = max(b["v_max"] * dt * n, 1e-9)
    xs, x0, lbx, ubx = [], [], [], []
    g, lbg, ubg = [], [], []
    cost, samples, control_slices = 0, [], []
    inf = float("inf")

    def constrain(expr, lo, hi):
        g.append(expr)
        lbg.append(lo)
        ubg.append(hi)

    for a in p["agents"]:
        u = ca.SX.sym(f"u{len(xs)}", n, 2)
        s = ca.SX.sym(f"s{len(xs)}", n, 3)  # (x, y, theta) after steps 1..n
        start = len(x0)
        xs += [ca.reshape(u.T, -1, 1), ca.reshape(s.T, -1, 1)]
        prev_v = min(max(a["previous"][0], b["v_min"]), b["v_max"])
        prev_w = min(max(a["previous"][1], -b["w_max"]), b["w_max"])
        guess = projected(a["guess"], (prev_v, prev_w), b, n)
        x, y, th = a["start"]
        rolled = []
        for gv, gw in guess:
            th += gw * dt
            x += dt * gv * math.cos(th)
            y += dt * gv * math.sin(th)
            rolled.append([x, y, th])
        for gv, gw in guess:
            x0 += [gv, gw]
            lbx += [b["v_min"], -b["w_max"]]
            ubx += [b["v_max"], b["w_max"]]
        control_slices.append((start, start + 2 * n))
        for q in rolled:
            x0 += q
            lbx += [-inf] * 3
            ubx += [inf] * 3
        px, py, pth = a["start"]
        running = 0
        pts = []
        for k in range(n):
            v, om = u[k, 0], u[k, 1]
            nth = pth + om * dt
            constrain(s[k, 2] - nth, 0, 0)
            constrain(s[k, 0] - (px + dt * v * ca.cos(s[k, 2])), 0, 0)
            constrain(s[k, 1] - (py + dt * v * ca.sin(s[k, 2])), 0, 0)
            px, py, pth = s[k, 0], s[k, 1], s[k, 2]
            pts.append((px, py, k + 1))
            pv, pw = (prev_v, prev_w) if k == 0 else (u[k - 1, 0], u[k - 1, 1])
            running += w["speed"] * ((v - b["v_max"]) / b["v_max"]) ** 2 + w["turn"] * (om / b["w_max"]) ** 2
            running += w["smooth"] * (((v - pv) / b["dv_max"]) ** 2 + ((om - pw) / b["dw_max"]) ** 2)
            constrain(v - pv, -b["dv_max"], b["dv_max"])
            constrain(om - pw, -b["dw_max"], b["dw_max"])
        pts += continuation(ca, px, py, pth, u[n - 1, 0], u[n - 1, 1], p)
        tx, ty, tth = a["target"]
        # wrap(theta_0 - theta_t) + (theta_N - theta_0): the wrapped heading error sortie uses.
        e0 = math.remainder(a["start"][2] - tth, 2 * math.pi)
        heading = e0 + (pth - a["start"][2])
        cost += w["terminal"] * ((px - tx) ** 2 + (py - ty) ** 2) / reach**2 + w["heading"] * heading**2 + running / n
        chords = half_chords_squared(ca.fmax, a["start"], pts, n)
        for c in a["obstacles"]:
            for (qx, qy, _), h2 in zip(pts, chords):
                constrain((qx - c[0]) ** 2 + (qy - c[1]) ** 2 - h2, (c[2] + p["r_safe"]) ** 2, inf)
        if p.get("arena"):
            # The world's edge binds the horizon and the stopping point (not the extension).
            x_lo, y_lo, x_hi, y_hi = p["arena"]
            for qx, qy, step in pts:
                if step is None or step <= n:
                    constrain(qx, x_lo, x_hi)
                    constrain(qy, y_lo, y_hi)
        for track in p.get("others", []):
            for qx, qy, step in pts:
                if step is not None:
                    ox, oy = position_at(track, step)
                    constrain((qx - ox) ** 2 + (qy - oy) ** 2, p["d_safe"] ** 2, inf)
        samples.append([q for q in pts if q[2] is not None])
    for i in range(len(samples)):
        for j in range(i + 1, len(samples)):
            for (xi, yi, _), (xj, yj, _) in zip(samples[i], samples[j]):
                constrain((xi - xj) ** 2 + (yi - yj) ** 2, p["d_safe"] ** 2, inf)
    nlp = {"x": ca.vertcat(*xs), "f": cost, "g": ca.vertcat(*g)}
    # The adaptive barrier update is the usual choice for NMPC (the monotone default needs
    # 2x the iterations here and declares the 4-UAV problem infeasible from sortie's guess).
    ipopt = {"print_level": 0, "sb": "yes", "max_iter": 500, "mu_strategy": "adaptive"}
    opts = {"print_time": False, "ipopt": {**ipopt, **(ipopt_options or {})}}
    solver = ca.nlpsol("ipopt_nmpc", "ipopt", nlp, opts)
    bounds = {"x0": x0, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}

    def controls_of(xopt):
        flat = [float(v) for v in xopt.full().ravel()]
        return [[flat[k : k + 2] for k in range(lo, hi, 2)] for lo, hi in control_slices]

    return solver, bounds, controls_of


def continuation(m, x, y, th, v, w, p):
    """The terminal extension and the stopping point, as sortie builds them (nmpc.rs):
    points every `stride` steps flying on at v with the turn rate unwound to zero at the rate
    limit, then 8 points along the line to where braking to v_min plus the turning radius at
    v_min takes it, straight ahead (obstacles only: their step is None). `m` is casadi or math."""
    dt, b, ext = p["dt"], p["bounds"], p["extension"]
    n, out, held = p["steps"], [], 0
    qx, qy, qth = x, y, th
    sign = m.sign(w) if m is not math else math.copysign(1.0, w) if w != 0 else 0.0
    fabs = m.fabs if m is not math else abs
    fmax = m.fmax if m is not math else max
    for k in range(1, ext["samples"] + 1):
        steps = k * ext["stride"]
        while held < steps:
            held += 1
            qth = qth + dt * sign * fmax(fabs(w) - held * b["dw_max"], 0)
            qx = qx + dt * v * m.cos(qth)
            qy = qy + dt * v * m.sin(qth)
        out.append((qx, qy, n + steps))
    if ext["samples"] > 0 and b["dv_max"] > 0 and b["w_max"] > 0:
        decel = b["dv_max"] / dt
        dist = fmax(v * v - b["v_min"] ** 2, 0) / (2 * decel) + b["v_min"] / b["w_max"]
        for j in range(1, STOP_SAMPLES + 1):
            f = j / STOP_SAMPLES
            out.append((x + f * dist * m.cos(th), y + f * dist * m.sin(th), None))
    return out


# The stopping line is checked at this many points from p_N to its end (nmpc.rs STOP_SAMPLES).
STOP_SAMPLES = 8


def half_chords_squared(fmax, start, pts, n):
    """h^2 per sample as sortie's `chord_halves`: half the longer chord to its neighbours
    along its path (start -> horizon -> extension; p_N -> stopping samples). The obstacle
    constraint is |q - c|^2 - h^2 >= (r + r_safe)^2, which keeps the chords outside too."""
    quarter = [0.0] * len(pts)

    def link(a, b):
        (ax, ay) = (start[0], start[1]) if a is None else pts[a][:2]
        d2 = ((pts[b][0] - ax) ** 2 + (pts[b][1] - ay) ** 2) / 4
        if a is not None:
            quarter[a] = fmax(quarter[a], d2)
        quarter[b] = fmax(quarter[b], d2)

    for b, (_, _, step) in enumerate(pts):
        if b == 0:
            link(None, 0)
        elif step is None and pts[b - 1][2] is not None:
            link(n - 1, b)
        else:
            link(b - 1, b)
    return quarter


def position_at(track, step):
    """A predicted trajectory at `step`; beyond its end, extrapolated from its last two points
    (as sortie's `position_at`)."""
    if step < len(track):
        return track[step]
    last = track[-1]
    before = track[-2] if len(track) >= 2 else last
    k = step + 1 - len(track)
    return (last[0] + (last[0] - before[0]) * k, last[1] + (last[1] - before[1]) * k)


def projected(guess, previous, b, steps):
    """sortie's projection of the guess onto the input constraints (a forward clamp), padded
    to the horizon with its last control (or the previous one) as sortie pads it."""
    out, (pv, pw) = [], previous
    if len(guess) < steps:
        guess = list(guess) + [list(guess[-1]) if guess else [pv, pw]] * (steps - len(guess))
    for v, om in guess[:steps]:
        v = min(max(v, pv - b["dv_max"], b["v_min"]), pv + b["dv_max"], b["v_max"])
        om = min(max(om, pw - b["dw_max"], -b["w_max"]), pw + b["dw_max"], b["w_max"])
        pv, pw = v, om
        out.append([v, om])
    return out


def evaluate(p, controls):
    """J and the largest violation (m) of explicit controls, in plain Python."""
    n, dt, b, w, ext = p["steps"], p["dt"], p["bounds"], p["weights"], p["extension"]
    reach = max(b["v_max"] * dt * n, 1e-9)
    cost, worst, tracks = 0.0, 0.0, []
    for a, u in zip(p["agents"], controls):
        x, y, th = a["start"]
        pv = min(max(a["previous"][0], b["v_min"]), b["v_max"])
        pw = min(max(a["previous"][1], -b["w_max"]), b["w_max"])
        pts, running = [], 0.0
        for v, om in u:
            th += om * dt
            x += dt * v * math.cos(th)
            y += dt * v * math.sin(th)
            pts.append((x, y))
            running += w["speed"] * ((v - b["v_max"]) / b["v_max"]) ** 2 + w["turn"] * (om / b["w_max"]) ** 2
            running += w["smooth"] * (((v - pv) / b["dv_max"]) ** 2 + ((om - pw) / b["dw_max"]) ** 2)
            worst = max(worst, b["v_min"] - v, v - b["v_max"], abs(om) - b["w_max"])
            pv, pw = v, om
        pts += [(qx, qy) for qx, qy, _ in continuation(math, x, y, th, u[-1][0], u[-1][1], p)]
        steps_of = list(range(1, n + 1)) + [q[2] for q in continuation(math, x, y, th, u[-1][0], u[-1][1], p)]
        tx, ty, tth = a["target"]
        e = math.remainder(th - tth, 2 * math.pi)
        cost += w["terminal"] * ((x - tx) ** 2 + (y - ty) ** 2) / reach**2 + w["heading"] * e * e + running / n
        chords = half_chords_squared(max, a["start"], [(qx, qy, s_) for (qx, qy), s_ in zip(pts, steps_of)], n)
        for c in a["obstacles"]:
            for (px, py), h2 in zip(pts, chords):
                worst = max(worst, math.sqrt((c[2] + p["r_safe"]) ** 2 + h2) - math.hypot(px - c[0], py - c[1]))
        if p.get("arena"):
            x_lo, y_lo, x_hi, y_hi = p["arena"]
            for (px, py), step in zip(pts, steps_of):
                if step is None or step <= n:
                    worst = max(worst, x_lo - px, px - x_hi, y_lo - py, py - y_hi)
        for track in p.get("others", []):
            for (px, py), step in zip(pts, steps_of):
                if step is not None:
                    ox, oy = position_at(track, step)
                    worst = max(worst, p["d_safe"] - math.hypot(px - ox, py - oy))
        tracks.append([q for q, s_ in zip(pts, steps_of) if s_ is not None])
    for i in range(len(tracks)):
        for j in range(i + 1, len(tracks)):
            for (xi, yi), (xj, yj) in zip(tracks[i], tracks[j]):
                worst = max(worst, p["d_safe"] - math.hypot(xi - xj, yi - yj))
    return cost, worst


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("problems")
    ap.add_argument("--repeats", type=int, default=20, help="IPOPT solves per problem to time (default 20)")
    ap.add_argument("--tolerance", type=float, default=0.01, help="relative cost agreement (default 0.01)")
    ap.add_argument("--feasibility", type=float, default=1e-3, help="largest allowed violation, m (default 1e-3)")
    ap.add_argument("--ipopt", action="append", default=[], metavar="KEY=VALUE", help="an IPOPT option (repeatable)")
    args = ap.parse_args()
    options = {}
    for kv in args.ipopt:
        key, _, value = kv.partition("=")
        try:
            options[key] = float(value) if "." in value or "e" in value else int(value)
        except ValueError:
            options[key] = value
    try:
        import casadi as ca
    except ImportError:
        print("casadi is not installed: pip install -r tools/requirements-mpc.txt", file=sys.stderr)
        return 2
    try:
        with open(args.problems) as f:
            problems = json.load(f)
    except (OSError, ValueError) as e:
        print(f"cannot read {args.problems}: {e}", file=sys.stderr)
        return 2
    failures, compared, skipped, ratios = [], 0, 0, []
    print(f"{'problem':<10} {'sortie J':>12} {'IPOPT J':>12} {'rel diff':>9} {'viol s/i (m)':>16} "
          f"{'sortie ms':>10} {'IPOPT ms':>9} {'IPOPT p95':>9} {'ratio':>7} {'eval ms':>7} {'IPOPT iter':>10}  status")
    for p in problems:
        times, own, controls, stats = [], [], None, {}
        solver, bounds, controls_of = build(p, ca, options)  # built once; only the solves are timed
        for _ in range(max(args.repeats, 1)):
            # The same starting point every time: sortie's guess (the shifted previous plan,
            # as in flight) and its rollout; wall time of the solve call alone.
            start = time.perf_counter()
            sol = solver(**bounds)
            times.append((time.perf_counter() - start) * 1e3)
            stats = solver.stats()
            own.append(sum(v for k, v in stats.items() if k.startswith("t_wall_nlp_")) * 1e3)
            controls = controls_of(sol["x"])
        ipopt_cost, ipopt_viol = evaluate(p, controls)
        ours = p["sortie"]
        both = stats.get("success", False) and ours["status"] == "Converged"
        if not both and not p.get("must_converge", True):
            # A problem logged in flight may have no feasible point: reported, not compared.
            print(f"{p['name']:<10} not compared: sortie {ours['status']} (violation {ours['violation']:.3g} m, "
                  f"{ours['solve_ms_median']:.3f} ms), IPOPT {stats.get('return_status')} after "
                  f"{stats.get('iter_count')} iterations ({statistics.median(times):.3f} ms)")
            skipped += 1
            continue
        compared += 1
        if not stats.get("success", False):
            failures.append(f"{p['name']}: IPOPT ended {stats.get('return_status')} after {stats.get('iter_count')} iterations")
        rel = abs(ours["cost"] - ipopt_cost) / max(abs(ipopt_cost), 1e-12)
        median = statistics.median(times)
        p95 = sorted(times)[min(len(times) - 1, round(0.95 * (len(times) - 1)))]
        ratio = median / max(ours["solve_ms_median"], 1e-9)
        ratios.append(ratio)
        print(f"{p['name']:<10} {ours['cost']:>12.6f} {ipopt_cost:>12.6f} {rel:>9.2e} "
              f"{ours['violation']:>7.1e}/{ipopt_viol:<8.1e} {ours['solve_ms_median']:>10.3f} {median:>9.3f} {p95:>9.3f} {ratio:>6.2f}x {statistics.median(own):>7.2f} {stats.get('iter_count', 0):>10}  {stats.get('return_status')}")
        if rel > args.tolerance:
            failures.append(f"{p['name']}: costs differ by {rel:.2%} (sortie {ours['cost']}, IPOPT {ipopt_cost})")
        for who, v in [("sortie", ours["violation"]), ("IPOPT", ipopt_viol)]:
            if v > args.feasibility:
                failures.append(f"{p['name']}: {who}'s solution violates a constraint by {v:.3g} m")
    if ratios:
        print(f"compared {compared} (ratio median {statistics.median(ratios):.1f}x, least {min(ratios):.1f}x), "
              f"{skipped} not compared (no feasible optimum on one side)")
    for f in failures:
        print("FAIL", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
