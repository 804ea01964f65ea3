"""`qauv linearize`: trim the plant, linearise it (model or FMU), print the analysis, write JSON and plots.

Writes DIR/linear.json (A, B, C, D, signal names, operating point and trim
thrusts; with --fmu also the discrete-time model), DIR/bode.png (Fbar1 -> u,
Fbar2 -> w, Fbar4 -> r) and DIR/poles.png (eigenvalues of A, poles and zeros of
those transfer functions).
"""
import json
import sys
from pathlib import Path

HELP = "trim the plant and linearise it with python-control (model, or a plant FMU)"


def add_arguments(parser):
    parser.add_argument("--speed", type=float, default=1.0, help="surge speed U in m/s (default 1)")
    parser.add_argument("--depth", type=float, default=10.0, help="depth Z in m (default 10)")
    parser.add_argument("--yaw-rate", type=float, default=0.0,
                        help="body yaw rate R in rad/s (default 0: straight cruise; else a steady turn)")
    parser.add_argument("--fmu", type=Path, help="linearise this plant FMU (QAUVPlant interface) at the model's "
                        "trim, by finite differences over one communication step")
    parser.add_argument("--out", type=Path, default=Path("results/linearize"),
                        help="output folder (default: results/linearize)")


def run(args):
    from qauv.cosim.engine.linearize_fmu import FmuLinearizationError, linearize_fmu
    from qauv.plant.linear import TrimError, linearize

    try:
        model, point = linearize(args.speed, args.depth, args.yaw_rate)
        discrete, linear = linearize_fmu(args.fmu, point.states, point.inputs) if args.fmu else (None, model)
    except (TrimError, FmuLinearizationError) as error:
        print(f"qauv linearize: {error}", file=sys.stderr)
        return 2
    print(summary(linear, point, args))
    if discrete is not None:
        print(f"FMU vs model: max |A_fmu - A_model| = {abs(linear.A - model.A).max():.2e}, "
              f"max |B_fmu - B_model| = {abs(linear.B - model.B).max():.2e}")
    args.out.mkdir(parents=True, exist_ok=True)
    for path in (write_json(args.out / "linear.json", linear, point, args, discrete), *write_plots(linear, args.out)):
        print(f"wrote {path}")
    return 0


def summary(linear, point, args):
    """The readable analysis: operating point, thrusts, modes, ranks, uncontrollable directions."""
    from qauv.plant.dynamics import STATE_NAMES, STATE_UNITS
    from qauv.plant import linear as lin

    kind = "steady turn" if args.yaw_rate else "straight cruise"
    source = f"FMU {args.fmu.name}" if args.fmu else "model"
    n = len(STATE_NAMES)
    lines = [f"QAUV linearised ({source}) at {kind}: U = {args.speed:g} m/s, Z = {args.depth:g} m, "
             f"R = {args.yaw_rate:g} rad/s",
             "operating point: " + ", ".join(f"{s} = {v:.4f} {u}" for s, v, u in zip(STATE_NAMES, point.states, STATE_UNITS)),
             "trim thrusts F1..F4: " + ", ".join(f"{f:.3f}" for f in point.inputs) + " N",
             "eigenvalue               wn (rad/s)  zeta"]
    for value, wn, zeta in lin.modes(linear):
        if value.imag >= 0:
            text = f"{value.real:.4f} ± {value.imag:.4f}j" if value.imag else f"{value.real:.4f}"
            lines.append(f"  {text:<22} {wn:9.4f}  {'-' if wn == 0 else f'{zeta:.3f}':>6}")
    uncontrollable = lin.uncontrollable_directions(linear)
    lines += [f"controllability rank {lin.controllability_rank(linear)} of {n}, "
              f"observability rank {lin.observability_rank(linear)} of {n}",
              "uncontrollable directions: " + ("; ".join(lin.describe_direction(d, STATE_NAMES)
                                                        for d in uncontrollable.T) or "none"),
              "not reached by thrust (left null space of B over u..r): "
              + "; ".join(lin.describe_direction(d, lin.NU_NAMES) for d in lin.unactuated_directions(linear).T)]
    return "\n".join(lines)


def write_json(path, linear, point, args, discrete=None):
    """DIR/linear.json: matrices, names, the operating point and its thrusts (SI units)."""
    from qauv.plant.dynamics import STATE_NAMES
    from qauv.plant.linear import INPUT_NAMES

    data = {"source": str(args.fmu) if args.fmu else "model",
            "operating_point": {"speed": args.speed, "depth": args.depth, "yaw_rate": args.yaw_rate,
                                "states": dict(zip(STATE_NAMES, point.states.tolist())),
                                "thrusts": dict(zip(INPUT_NAMES, point.inputs.tolist()))},
            "states": list(linear.state_labels), "inputs": list(linear.input_labels),
            "outputs": list(linear.output_labels),
            **{name: getattr(linear, name).tolist() for name in ("A", "B", "C", "D")}}
    if discrete is not None:
        data["discrete"] = {"dt": discrete.dt, "A": discrete.A.tolist(), "B": discrete.B.tolist()}
    path.write_text(json.dumps(data, indent=1))
    return path


def write_plots(linear, out):
    """DIR/bode.png and DIR/poles.png; returns their paths."""
    import control
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from qauv.plant.linear import transfer_functions

    tfs = transfer_functions(linear)
    labels = [f"{i} -> {o}" for i, o in tfs]
    paths = out / "bode.png", out / "poles.png"
    plot = control.bode_plot(list(tfs.values()), label=labels, title="Decoupled inputs to velocities")
    plot.figure.savefig(paths[0], dpi=120)
    plt.close(plot.figure)
    eigenvalues = control.PoleZeroData(linear.poles(), np.array([]), sysname="A")
    plot = control.pole_zero_plot([eigenvalues] + [control.pole_zero_map(g) for g in tfs.values()],
                                  label=["eigenvalues of A"] + labels, grid=False,
                                  title="Eigenvalues of A; transfer-function poles (x) and zeros (o)")
    plot.figure.savefig(paths[1], dpi=120)
    plt.close(plot.figure)
    return list(paths)
